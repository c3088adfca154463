"""The arms: one Arm handle for the PUMA or a user's URDF/SDF arm, the sensor and ball tool bodies, the
scenario's robot: section, numerical IK, model-info, joint limits (docs/arms.md).
"""
