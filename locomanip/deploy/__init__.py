"""Robot-side controller: the exported ONNX policies at 50 Hz with numpy and onnxruntime only.

Nothing here imports torch, torchrl or the training env: the observation builder
(``observations.py``) is written again from the exported metadata, so that the golden-trace
test (training observations == deploy observations) checks two independent implementations.
``python -m locomanip.deploy sim2sim ...`` runs the controller against a MuJoCo model that
differs from training (``sim2sim.py``).
"""

from locomanip.deploy.controller import Commands, Controller, JointCommand, RobotState
from locomanip.deploy.policy import OnnxPolicy

__all__ = ["Commands", "Controller", "JointCommand", "OnnxPolicy", "RobotState"]
