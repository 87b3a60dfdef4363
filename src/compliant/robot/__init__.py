"""Real robots: the force loop of every simulation on a robot's own interface.

``loop`` (the phases, the watchdog, the records), ``params`` and ``path`` (the motion
along a surface, ``ruckig``) need no robot library;
``franka`` needs the extra ``compliant[franka]`` (pylibfranka), ``franka_sim`` the extra
``compliant[franka-sim]`` (franky-sim).
"""
