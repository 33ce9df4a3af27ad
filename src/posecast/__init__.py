"""posecast: 3D human motion prediction with Structured Prediction Layers (Aksan et al., ICCV 2019)."""

__version__ = "0.1.0"
