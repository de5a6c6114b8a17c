//! MuJoCo's soft joint limits, as an explicit one-sided joint torque.
//!
//! rapier's own limits are hard: they project a violating joint back into range and then
//! remove the velocity the correction made. MuJoCo's are soft springs (`solreflimit`,
//! `solimplimit`) whose push-back leaves the joint moving. The difference is not academic
//! here: the ant's nominal pose has every ankle 30° outside its range, so every ant episode
//! starts by resolving that violation. In MuJoCo the ankles kick to ≈ 61° and the ant settles
//! at z ≈ 0.47; with rapier's hard limit they stop at 30° and it settles at 0.36.
//!
//! The torque follows MuJoCo's constraint model for one active limit (MuJoCo docs,
//! "Computation / Soft constraints"): reference acceleration aref = −b·v − k·d(r)·pos with
//! b = 2/(dmax·timeconst), k = 1/(dmax²·timeconst²·dampratio²), and force
//! f = d(r)·(aref − a0)/A, clipped at 0 (a limit only pushes). A is the joint's inverse inertia
//! at qpos0 (MuJoCo's `dof_invweight0`). Deviation: MuJoCo's free acceleration a0 includes every
//! force on the joint; here it includes the joint's own actuator torque, the only large one a
//! limit has to resist.
//!
//! MuJoCo integrates the ant with RK4, which re-evaluates the limit force within the step and so
//! follows the stiff limit spring closely; one explicit evaluation per 0.01 s step overshoots it
//! (b·dt ≈ 1) and throws the ankles back out of the limit. With `integrator = "rk4"` the limit's
//! own spring-damper ODE is integrated over the step by RK4 and the torque is its mean: the
//! same step response as MuJoCo's, on rapier's integrator for everything else.

use serde::Deserialize;

/// How the limit force is evaluated over a physics step (the MJCF `<option integrator>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitIntegrator {
    /// Once, at the start of the step (MuJoCo's default Euler).
    Euler,
    /// By RK4 over the step (MuJoCo's `integrator="RK4"`).
    Rk4,
}

/// The soft-limit parameters of a robot's hinge joints.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftLimit {
    /// MuJoCo `solreflimit`: (timeconst, dampratio).
    pub solref: [f32; 2],
    /// MuJoCo `solimplimit`: (dmin, dmax, width), with MuJoCo's default midpoint 0.5, power 2.
    pub solimp: [f32; 3],
    /// The robot's integrator, which decides how the limit force is evaluated.
    pub integrator: LimitIntegrator,
}

impl SoftLimit {
    /// MuJoCo's impedance d(r) for a violation depth `depth` ≥ 0.
    fn impedance(&self, depth: f32) -> f32 {
        let [dmin, dmax, width] = self.solimp;
        let x = if width > 0.0 {
            (depth / width).min(1.0)
        } else {
            1.0
        };
        let s = if x <= 0.5 {
            2.0 * x * x
        } else {
            1.0 - 2.0 * (1.0 - x) * (1.0 - x)
        };
        dmin + (dmax - dmin) * s
    }

    /// The limit torque over a physics step of `dt` on a hinge at angle `q` and rate `qd` with
    /// range `[lo, hi]`, inverse inertia `inv_weight` and applied actuator torque `applied`.
    /// Zero inside the range.
    pub fn torque(
        &self,
        range: [f32; 2],
        q: f32,
        qd: f32,
        inv_weight: f32,
        applied: f32,
        dt: f32,
    ) -> f32 {
        // `sign` is the direction that pushes back into range, `depth` the violation.
        let (depth, sign) = if q < range[0] {
            (range[0] - q, 1.0)
        } else if q > range[1] {
            (q - range[1], -1.0)
        } else {
            return 0.0;
        };
        let [timeconst, dampratio] = self.solref;
        let dmax = self.solimp[1];
        let b = 2.0 / (dmax * timeconst);
        let k = 1.0 / (dmax * dmax * timeconst * timeconst * dampratio * dampratio);
        let d = self.impedance(depth);
        // In constraint coordinates (position −depth, rate sign·qd) the limit alone gives the
        // acceleration d·aref = d·(−b·rate + k·d·depth).
        let accel = |depth: f32, rate: f32| d * (-b * rate + k * d * depth);
        let rate = sign * qd;
        let limit_accel = match self.integrator {
            LimitIntegrator::Euler => accel(depth, rate),
            LimitIntegrator::Rk4 => {
                let (k1x, k1v) = (rate, accel(depth, rate));
                let (k2x, k2v) = (
                    rate + 0.5 * dt * k1v,
                    accel(depth - 0.5 * dt * k1x, rate + 0.5 * dt * k1v),
                );
                let (k3x, k3v) = (
                    rate + 0.5 * dt * k2v,
                    accel(depth - 0.5 * dt * k2x, rate + 0.5 * dt * k2v),
                );
                let k4v = accel(depth - dt * k3x, rate + dt * k3v);
                (k1v + 2.0 * k2v + 2.0 * k3v + k4v) / 6.0
            }
        };
        let force = limit_accel / inv_weight - d * sign * applied;
        sign * force.max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ANT: SoftLimit = SoftLimit {
        solref: [0.02, 1.0],
        solimp: [0.9, 0.95, 0.001],
        integrator: LimitIntegrator::Euler,
    };
    const DT: f32 = 0.01;

    #[test]
    fn pushes_back_only_when_outside_and_only_outwards() {
        let range = [0.5, 1.2];
        assert_eq!(ANT.torque(range, 0.8, 3.0, 1.0, 0.0, DT), 0.0);
        assert!(ANT.torque(range, 0.0, 0.0, 1.0, 0.0, DT) > 0.0);
        assert!(ANT.torque(range, 1.3, 0.0, 1.0, 0.0, DT) < 0.0);
        // Moving back into range fast enough: the limit does not pull.
        assert_eq!(ANT.torque(range, 0.49, 100.0, 1.0, 0.0, DT), 0.0);
    }

    #[test]
    fn resists_the_actuator_like_mujoco() {
        // Held at a tiny violation, the limit cancels the fraction d of a torque pushing out
        // of range: the remainder is the spring's.
        let range = [0.0, 1.0];
        let push = ANT.torque(range, -1e-6, 0.0, 1.0, -150.0, DT);
        let d = ANT.impedance(1e-6);
        assert!((push - d * 150.0).abs() < 1e-2, "{push}");
    }

    #[test]
    fn impedance_ramps_from_dmin_to_dmax_over_the_width() {
        let lim = SoftLimit {
            solref: [0.02, 1.0],
            solimp: [0.0, 0.8, 0.03],
            integrator: LimitIntegrator::Euler,
        };
        assert_eq!(lim.impedance(0.0), 0.0);
        assert!((lim.impedance(0.015) - 0.4).abs() < 1e-6);
        assert!((lim.impedance(0.1) - 0.8).abs() < 1e-6);
    }

    #[test]
    fn rk4_follows_the_stiff_spring_where_one_euler_step_overshoots() {
        // A joint entering its limit fast: one explicit evaluation reverses it within a step
        // (b·dt ≈ 1), RK4 brakes it to about the critically damped rate.
        let rk4 = SoftLimit {
            integrator: LimitIntegrator::Rk4,
            ..ANT
        };
        let (q, qd) = (1.0e-3, 10.0);
        let range = [-1.0, 0.0];
        let v_euler = qd + DT * ANT.torque(range, q, qd, 1.0, 0.0, DT);
        let v_rk4 = qd + DT * rk4.torque(range, q, qd, 1.0, 0.0, DT);
        assert!(v_euler < 0.0, "{v_euler}");
        assert!(v_rk4 > 0.0 && v_rk4 < 0.5 * qd, "{v_rk4}");
    }
}
