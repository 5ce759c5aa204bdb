//! Robot model: URDF → kinematic tree, kinematics, dynamics, centroidal terms (DESIGN §6.1).
