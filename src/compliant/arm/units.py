"""The one place where the paper's units meet MuJoCo's: inch and pound-force to SI."""

IN = 0.0254  #: metres per inch
LBF = 4.4482216152605  #: newtons per pound-force

__all__ = ["IN", "LBF"]
