"""ROS-free core of motor_drive: models, transforms, EKF, control, scenarios."""
