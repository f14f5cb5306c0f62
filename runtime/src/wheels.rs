//! Every motor's command of a wheeled base at one instant, as the generated
//! `wheel_commands` returns it.

use nalgebra::{RealField, SVector};

/// The commands of a base's built wheels (in the model's `WHEELS` order) and castors (in
/// `CASTORS` order) at one instant: what each drive and steering motor is to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelCommands<T: RealField + Copy, const W: usize, const C: usize> {
    /// Each wheel's angle β w.r.t. the body axis (rad).
    pub angles: SVector<T, W>,
    /// Each wheel's rim speed along its rolling direction (m/s).
    pub speeds: SVector<T, W>,
    /// Each wheel's rotation rate, rim speed over radius (rad/s); `None` where the model
    /// does not give every wheel's radius.
    pub rates: Option<SVector<T, W>>,
    /// Each wheel's steering rate β̇ (rad/s): u_φ for an independent wheel, 0 for fixed and
    /// Swedish ones.
    pub steering_rates: SVector<T, W>,
    /// Each castor's swivel rate ψ̇ w.r.t. the body (rad/s).
    pub castor_rates: SVector<T, C>,
    /// Each castor's rim speed (m/s).
    pub castor_speeds: SVector<T, C>,
    /// The base's distance from a pole of G_p: 0 at a pole, where the drive inputs stop
    /// determining the motion (see the generated `base_singularity`).
    pub singularity: T,
}

impl<T: RealField + Copy, const W: usize, const C: usize> WheelCommands<T, W, C> {
    /// Whether every command is finite (no NaN or infinity to send to a motor driver).
    pub fn is_finite(&self) -> bool {
        let all = |v: &[T]| v.iter().all(|x| x.is_finite());
        all(self.angles.as_slice())
            && all(self.speeds.as_slice())
            && self.rates.as_ref().is_none_or(|r| all(r.as_slice()))
            && all(self.steering_rates.as_slice())
            && all(self.castor_rates.as_slice())
            && all(self.castor_speeds.as_slice())
    }
}
