//! The paper's scenario data (docs/model.md §6, the paper's Table 1).

use nalgebra::Vector3;

use crate::inertia::{InertiaError, InertialParams};

/// Payload mass, kg.
pub const PAYLOAD_MASS: f64 = 5.0;
/// Payload principal inertia about its centre of mass, `[I_xx, I_yy, I_zz]`, kg m².
pub const PAYLOAD_INERTIA: [f64; 3] = [1.4255, 1.4255, 0.8411];
/// Centre of mass relative to `P_s` (the paper's `d̄`, printed "0.74, 0.0.1, −0.2" and read as
/// `[0.74, 0.1, −0.2]`), payload frame, m.
pub const PAYLOAD_COM: [f64; 3] = [0.74, 0.1, -0.2];
/// Grasp points `d_1 … d_4` relative to `P_s`, payload frame, m.
pub const GRASP_POINTS: [[f64; 3]; 4] = [
    [-0.8, 1.2, 0.1],
    [1.0, 1.0, 0.1],
    [1.0, -0.7, 0.1],
    [-0.7, -1.1, 0.1],
];
/// Gripper rod `l_g`: the grasp point relative to the vehicle's centre of mass, vehicle frame, m.
pub const GRIPPER_ROD: [f64; 3] = [0.1, 0.0, -0.3];

/// The paper's payload about `P_s`, in its body frame.
pub fn payload() -> Result<InertialParams, InertiaError> {
    InertialParams::with_principal_inertia(
        PAYLOAD_MASS,
        Vector3::from(PAYLOAD_COM),
        Vector3::from(PAYLOAD_INERTIA),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_paper_payload_is_physical() {
        let p = super::payload().expect("Table 1 describes a physical body");
        assert_eq!(p.mass(), 5.0);
    }
}
