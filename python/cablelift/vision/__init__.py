"""What a robot's downward tag camera sees: the camera model and a ray-cast image renderer."""

from .camera import CameraModel, bearings, camera_pose_in_world, project_points

__all__ = [
    "CameraModel",
    "bearings",
    "camera_pose_in_world",
    "project_points",
]
