"""docs/img holds what its commands make (tools/docs_images.py regenerates it)."""

import importlib.util
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "docs_images.py"
spec = importlib.util.spec_from_file_location("docs_images", TOOL)
docs_images = importlib.util.module_from_spec(spec)
spec.loader.exec_module(docs_images)


def test_every_docs_image_has_its_command():
    on_disk = {p.name for p in docs_images.DOCS.glob("*.png")}
    assert on_disk == set(docs_images.IMAGES)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("docs-img")
    return docs_images.make(root, set(docs_images.COMMANDS) - docs_images.SLOW)


@pytest.mark.parametrize(
    "name",
    sorted(n for n, (folder, _) in docs_images.IMAGES.items() if folder not in docs_images.SLOW),
)
def test_docs_image_is_what_its_command_makes(made, same_image, name):
    if name == "arm.png" and name not in made:
        pytest.skip("no OpenGL here: the arm picture is not rendered (reproduce says so)")
    same_image(made[name], docs_images.DOCS / name)
