"""The G1's low-level interface: the robot controller (``run.py``: the safety state machine of
``fsm.py`` around ``deploy.Controller``), the MuJoCo bridge that plays the robot on the same DDS
topics (``bridge.py``), the ``unitree_hg`` messages (``messages.py``, needs ``.[robot]``), their
CRC (``crc.py``), the wireless remote (``remote.py``) and the state the policies read beyond the
LowState (``estimator.py``). ``docs/deploy.md`` has the procedure on the robot."""
