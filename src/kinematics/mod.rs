//! Kinematics of the linear delta and the agile-eye wrist.
