"""Eye-in-hand vision: camera model and RGB-D frames (``camera_model``), off-screen rendering
(``renderer``), blue-blob detection (``detector``), IBVS laws of eqs. 9–13 (``ibvs``) and the
wrist reference integrator (``wrist_reference``). Timings: ``python -m sag_app.vision.bench``."""
