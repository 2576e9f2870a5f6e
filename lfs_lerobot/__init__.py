"""lfs-lerobot: the Learning-from-Scratch visuo-motor BC baseline inside the LeRobot ecosystem."""

__version__ = "0.1.0"
