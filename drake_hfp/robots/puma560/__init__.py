"""The PUMA 560: its DH kinematics and closed-form IK, and its model in a MultibodyPlant."""
