//! Per-scenario default weights and the validated user overrides.
//!
//! Starting points are thesis Table 7.2 (Q = q I₁₂ on the state error, R = r I₄ on the
//! input term) and Table 6.1 (blend α):
//!
//! | controller | smooth | helix | lines | spiral |
//! |---|---|---|---|---|
//! | MPC  q / r (thesis) | 1 / 0.05 | 1 / 0.05 | 1 / 0.01 | 1 / 0.05 |
//! | SDRE q / r (thesis) | 30 / 1 | 0.35 / 0.01 | 100 / 3 | 100 / 0.1 |
//! | NMPC q / r (thesis) | 100 / 0.1 | 100 / 0.5 | 100 / 1 | 20 / 0.1 |
//! | blend q / r (thesis) | 100 / 0.1 | 100 / 0.5 | 100 / 1 | 20 / 0.1 |
//! | blend α (Table 6.1) | 0.90 | 0.75 | 0.90 | 0.95 |
//!
//! The values actually used (tuned, identical on all four scenarios) are per-state
//! diagonal weights, in state order `[x y z | φ θ ψ | u v w | p q r]`:
//!
//! | controller | Q (pos / att / vel / rate) | R | α |
//! |---|---|---|---|
//! | MPC, NMPC, blend (NMPC part) | 1000 / 10 / 10 / 1 | 0.05 (on Δu) | — |
//! | SDRE, blend (SDRE part) | 1000 / 10 / 10 / 1 | 0.1 (on F − F_h) | — |
//! | blend | | | Table 6.1 |
//!
//! The `hover` task (set-point regulation from starts up to ~1.7 m away) weighs roll,
//! pitch and their rates 10× more ([`HOVER_Q`]) and limits the NMPC's and the blend's
//! predicted tilt to [`HOVER_MAX_TILT`]; the SDRE planning with lagging motors takes 10× its
//! input weight ([`LAGGED_SDRE_INPUT_WEIGHT_FACTOR`]). The thesis scenarios on the ideal plant keep
//! the table above.
//!
//! Why: with Q = q I the thesis weighs a 1 m position error like a 1 rad attitude error or
//! a 1 rad/s rate error, so the controllers trade position accuracy for quiet attitude and
//! lag the reference by tens of centimetres (our first runs with the thesis values gave
//! 0.07–0.34 m average RMS). Raising the position weight 100× over velocity/attitude and
//! 1000× over the rates, with R small, cut the average RMS of every controller below
//! 0.05 m on every scenario (see the closed-loop tests) while the thrusts stay within
//! bounds and |θ| below 0.6 rad.
//! For MPC/NMPC, R weighs the input moves Δu (eq. 3.10); for SDRE it weighs the thrust
//! deviation from hover (eq. 4.3). Only the ratio q/r shapes the control law.

use crate::error::{Error, Result};

/// Diagonal quadratic weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    /// State-error weights, in state order `[x y z φ θ ψ u v w p q r]` (1/m², 1/rad², …).
    pub q: [f64; 12],
    /// Input weights per rotor, 1/N².
    pub r: [f64; 4],
}

impl Weights {
    /// Q = q I₁₂, R = r I₄.
    pub fn scalar(q: f64, r: f64) -> Self {
        Self {
            q: [q; 12],
            r: [r; 4],
        }
    }
}

/// Optional overrides of a controller's defaults. `None` keeps the default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerOptions {
    /// Scalar state weight: Q = q I₁₂.
    pub q: Option<f64>,
    /// Scalar input weight: R = r I₄.
    pub r: Option<f64>,
    /// Per-state weights (overrides `q`).
    pub q_diag: Option<[f64; 12]>,
    /// Per-rotor input weights (overrides `r`).
    pub r_diag: Option<[f64; 4]>,
    /// Prediction horizon N (MPC/NMPC/blend), steps.
    pub horizon: Option<usize>,
    /// Control horizon M ≤ N, steps.
    pub control_horizon: Option<usize>,
    /// Blend factor α ∈ [0, 1]: U = α U_nmpc + (1 − α) U_sdre.
    pub alpha: Option<f64>,
    /// Interior-point iteration limit of clarabel (0 forces a fallback; for tests).
    pub max_iter: Option<u32>,
    /// Call clarabel at every step even when the unconstrained optimum is feasible
    /// (default false; see [`super::qp::CondensedMpcQp::set_shortcut`]).
    pub clarabel_every_step: Option<bool>,
    /// Solver of the MPCs' constrained QPs (default [`QpSolver::Clarabel`]).
    pub qp_solver: Option<QpSolver>,
    /// Roll limit on predicted states, rad (default π; [`HOVER_MAX_TILT`] for the NMPC and the blend in `hover`).
    pub max_roll: Option<f64>,
    /// Pitch limit on predicted states, rad (default π/2; [`HOVER_MAX_TILT`] for the NMPC and the blend in
    /// `hover`).
    pub max_pitch: Option<f64>,
    /// Bound on the yaw error the controllers act on, rad (default
    /// [`super::DEFAULT_MAX_YAW_ERROR`]; see [`super::ControlFrame`]).
    pub max_yaw_error: Option<f64>,
    /// |θ| (rad, in (0, π/2)) from which the controllers hand over to their fallback law
    /// (default [`super::DEFAULT_PITCH_GUARD`]).
    pub pitch_guard: Option<f64>,
}

/// Solver of the MPCs' QPs when the unconstrained optimum breaks a thrust bound.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QpSolver {
    /// clarabel's interior-point method (`qp_solver="clarabel"`, the default).
    #[default]
    Clarabel,
    /// The exact active-set solve of the box-constrained QP, certified by its KKT
    /// conditions, with clarabel where it does not certify an optimum
    /// (`qp_solver="active_set"`; see [`super::qp::CondensedMpcQp::set_active_set`]).
    /// The same optimum (to clarabel's tolerance), about 4× cheaper on average for the NMPC.
    ActiveSet,
}

impl QpSolver {
    /// Keyword names, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["clarabel", "active_set"];

    /// The solver named `name` (one of [`QpSolver::NAMES`]).
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "clarabel" => Ok(Self::Clarabel),
            "active_set" => Ok(Self::ActiveSet),
            _ => Err(crate::keywords::unknown("QP solver", name, &Self::NAMES)),
        }
    }
}

/// Fully resolved configuration of one controller.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Weights of the controller (for the blend: of its NMPC part).
    pub weights: Weights,
    /// Weights of the SDRE part of the blend.
    pub sdre_weights: Weights,
    /// Prediction horizon N.
    pub horizon: usize,
    /// Control horizon M.
    pub control_horizon: usize,
    /// Blend factor α.
    pub alpha: f64,
    /// clarabel iteration limit.
    pub max_iter: u32,
    /// Call clarabel at every step.
    pub clarabel_every_step: bool,
    /// Solver of the constrained QPs.
    pub qp_solver: QpSolver,
    /// Roll limit, rad.
    pub max_roll: f64,
    /// Pitch limit, rad.
    pub max_pitch: f64,
    /// Bound on the yaw error acted on, rad.
    pub max_yaw_error: f64,
    /// |θ| from which the fallback law acts, rad.
    pub pitch_guard: f64,
}

fn check_weight(name: &str, v: f64, allow_zero: bool) -> Result<()> {
    let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
    if ok {
        Ok(())
    } else {
        Err(Error::InvalidParameter(format!(
            "{name} must be a finite number {}, got {v}",
            if allow_zero { "≥ 0" } else { "> 0" }
        )))
    }
}

impl ControllerOptions {
    /// Checks every given override.
    pub fn validate(&self) -> Result<()> {
        self.validate_weights()?;
        self.validate_horizons()?;
        if let Some(a) = self.alpha {
            if !(a.is_finite() && (0.0..=1.0).contains(&a)) {
                return Err(Error::InvalidParameter(format!(
                    "alpha must be in [0, 1], got {a}"
                )));
            }
        }
        self.validate_angles()
    }

    /// Checks the weight overrides `q`, `r`, `q_diag` and `r_diag`.
    fn validate_weights(&self) -> Result<()> {
        if let Some(q) = self.q {
            check_weight("q", q, false)?;
        }
        if let Some(r) = self.r {
            check_weight("r", r, false)?;
        }
        if let Some(qd) = &self.q_diag {
            for (i, v) in qd.iter().enumerate() {
                check_weight(&format!("q_diag[{i}]"), *v, true)?;
            }
        }
        if let Some(rd) = &self.r_diag {
            for (i, v) in rd.iter().enumerate() {
                check_weight(&format!("r_diag[{i}]"), *v, false)?;
            }
        }
        Ok(())
    }

    /// Checks the prediction horizon N and the control horizon M ≤ N (steps).
    fn validate_horizons(&self) -> Result<()> {
        if let Some(n) = self.horizon {
            if !(1..=400).contains(&n) {
                return Err(Error::InvalidParameter(format!(
                    "horizon N must be in 1..=400, got {n}"
                )));
            }
        }
        if let Some(m) = self.control_horizon {
            if m == 0 {
                return Err(Error::InvalidParameter(
                    "control horizon M must be ≥ 1".into(),
                ));
            }
            if let Some(n) = self.horizon {
                if m > n {
                    return Err(Error::InvalidParameter(format!(
                        "control horizon M = {m} exceeds the prediction horizon N = {n}"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Checks the angle limits (rad): roll, pitch, yaw error and the pitch guard.
    fn validate_angles(&self) -> Result<()> {
        for (name, v) in [
            ("max_roll", self.max_roll),
            ("max_pitch", self.max_pitch),
            ("max_yaw_error", self.max_yaw_error),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::InvalidParameter(format!(
                        "{name} must be a positive angle in rad, got {v}"
                    )));
                }
            }
        }
        if let Some(g) = self.pitch_guard {
            if !(g.is_finite() && g > 0.0 && g < std::f64::consts::FRAC_PI_2) {
                return Err(Error::InvalidParameter(format!(
                    "pitch_guard must be an angle in (0, pi/2) rad, got {g}"
                )));
            }
        }
        Ok(())
    }

    /// Resolves the defaults of `controller` on `scenario` with these overrides.
    pub fn resolve(&self, controller: &str, scenario: &str) -> Result<ControllerConfig> {
        self.validate()?;
        let mut weights = default_weights(controller, scenario)?;
        let sdre_weights = default_weights("sdre", scenario)?;
        if let Some(q) = self.q {
            weights.q = [q; 12];
        }
        if let Some(r) = self.r {
            weights.r = [r; 4];
        }
        if let Some(qd) = self.q_diag {
            weights.q = qd;
        }
        if let Some(rd) = self.r_diag {
            weights.r = rd;
        }
        let horizon = self.horizon.unwrap_or(40);
        let control_horizon = self.control_horizon.unwrap_or(25.min(horizon));
        if control_horizon > horizon {
            return Err(Error::InvalidParameter(format!(
                "control horizon M = {control_horizon} exceeds the prediction horizon N = {horizon}"
            )));
        }
        let sdc_planner = matches!(controller, "nmpc" | "blended");
        let tilt = (scenario == "hover" && sdc_planner).then_some(HOVER_MAX_TILT);
        Ok(ControllerConfig {
            weights,
            sdre_weights,
            horizon,
            control_horizon,
            alpha: self.alpha.unwrap_or(default_alpha(scenario)),
            max_iter: self.max_iter.unwrap_or(100),
            clarabel_every_step: self.clarabel_every_step.unwrap_or(false),
            qp_solver: self.qp_solver.unwrap_or_default(),
            max_roll: self
                .max_roll
                .unwrap_or(tilt.unwrap_or(std::f64::consts::PI)),
            max_pitch: self
                .max_pitch
                .unwrap_or(tilt.unwrap_or(std::f64::consts::FRAC_PI_2)),
            max_yaw_error: self
                .max_yaw_error
                .unwrap_or(super::frame::DEFAULT_MAX_YAW_ERROR),
            pitch_guard: self
                .pitch_guard
                .unwrap_or(super::experts::fallback::DEFAULT_PITCH_GUARD),
        })
    }
}

/// Blend factor α of thesis Table 6.1 (`random` and `hover` use the smooth value).
pub fn default_alpha(scenario: &str) -> f64 {
    match scenario {
        "helix" => 0.75,
        "spiral" => 0.95,
        _ => 0.90,
    }
}

/// Default weights of `controller` on `scenario` (the tuned table of the module docs).
///
/// `scenario` must be known (`random` and `hover` are accepted); the tuned weights are
/// the same on every scenario.
pub fn default_weights(controller: &str, scenario: &str) -> Result<Weights> {
    let s = match scenario {
        "smooth" | "random" | "hover" => 0,
        "helix" => 1,
        "lines" => 2,
        "spiral" => 3,
        other => return Err(Error::UnknownScenario(other.to_string())),
    };
    let _ = s;
    let q = if scenario == "hover" {
        HOVER_Q
    } else {
        TUNED_Q
    };
    let r = match controller {
        "mpc" | "nmpc" | "blended" => 0.05,
        "sdre" => 0.1,
        other => {
            return Err(Error::InvalidParameter(format!(
                "unknown controller {other:?}: expected one of mpc, sdre, nmpc, blended"
            )))
        }
    };
    Ok(Weights { q, r: [r; 4] })
}

/// Tuned state weights: position 1000, attitude 10, velocity 10, rates 1.
pub const TUNED_Q: [f64; 12] = [
    1000.0, 1000.0, 1000.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 1.0, 1.0, 1.0,
];

/// State weights of the `hover` task (every controller): [`TUNED_Q`] with roll and pitch
/// 100 and the three body rates 10. `Hover-v0` starts up to ~1.7 m from its set point,
/// tilted up to 0.3 rad and turning at up to 0.5 rad/s, where the tracking weights (tuned
/// for errors of centimetres) saturate the rotors and drive the SDRE into a growing
/// roll/pitch oscillation: `examples/expert_plants.rs all all motor,ctbr hover 100` gives
/// SDRE 21, NMPC 19, blend 32 crashes of 100 on the thesis airframe with [`TUNED_Q`],
/// none with these weights and [`HOVER_MAX_TILT`]. The yaw rate's weight (10, not the
/// tracking weights' 1) is for the Crazyflie, whose yaw moment is small beside its roll and
/// pitch moments: with weight 1 the NMPC let the yaw rate grow to 30 rad/s and lost the set
/// point from 4 of 20 starts in motor mode (`expert_plants nmpc cf2x motor hover 20`),
/// none with 10.
pub const HOVER_Q: [f64; 12] = [
    1000.0, 1000.0, 1000.0, 100.0, 100.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0,
];

/// Roll and pitch limit on the NMPC's and the blend's predicted states in the `hover` task,
/// rad (elsewhere π and π/2, no limit): from a start a metre away the NMPC otherwise plans a
/// roll past 1 rad and overturns. The linear MPC, linearized at hover, does not plan such
/// rolls; the limit would only add constrained solves (3× its solve time and hover-LQR
/// fallbacks at some starts, where the limit and the start's rates leave no feasible plan).
pub const HOVER_MAX_TILT: f64 = 0.5;

/// Factor on the SDRE's default input weight when it plans with lagging motors (the
/// 16-state model; not when `r` or `r_diag` is given). With cheap inputs the lag-augmented
/// LQR overdrives the commands to hurry slow rotors, saturates them at the corners of
/// `lines` and loses the attitude (the Crazyflie, τ_m = 0.15 s, crashes `lines` at 3.3 s).
/// Measured on the Crazyflie in motor mode, average RMS cm smooth / helix / lines /
/// spiral: 5.61 / 3.54 / crash / 2.34 at 1×, 5.25 / 4.07 / 3.76 / 2.65 at 10× (without
/// lag the same SDRE flies 3.43 / 3.07 / 2.30 / 2.07).
pub const LAGGED_SDRE_INPUT_WEIGHT_FACTOR: f64 = 10.0;

/// Thesis Table 7.2 scalar weights (q, r) of `controller` on `scenario`, the starting
/// point of the tuning; use them with [`ControllerOptions::q`] and [`ControllerOptions::r`].
pub fn thesis_weights(controller: &str, scenario: &str) -> Option<(f64, f64)> {
    let s = ["smooth", "helix", "lines", "spiral"]
        .iter()
        .position(|x| *x == scenario)?;
    Some(match controller {
        "mpc" => [(1.0, 0.05), (1.0, 0.05), (1.0, 0.01), (1.0, 0.05)][s],
        "sdre" => [(30.0, 1.0), (0.35, 0.01), (100.0, 3.0), (100.0, 0.1)][s],
        "nmpc" | "blended" => [(100.0, 0.1), (100.0, 0.5), (100.0, 1.0), (20.0, 0.1)][s],
        _ => return None,
    })
}

/// Keyword names accepted by [`ControllerOptions::apply`].
pub const CONTROLLER_KEYWORDS: [&str; 14] = [
    "q",
    "r",
    "q_diag",
    "r_diag",
    "horizon",
    "control_horizon",
    "alpha",
    "max_iter",
    "clarabel_every_step",
    "qp_solver",
    "max_roll",
    "max_pitch",
    "max_yaw_error",
    "pitch_guard",
];

impl ControllerOptions {
    /// Applies one keyword override (see [`CONTROLLER_KEYWORDS`]).
    pub fn apply(&mut self, key: &str, value: &crate::keywords::ParamValue) -> Result<()> {
        match key {
            "q" => self.q = Some(value.number(key)?),
            "r" => self.r = Some(value.number(key)?),
            "q_diag" => self.q_diag = Some(value.list::<12>(key)?),
            "r_diag" => self.r_diag = Some(value.list::<4>(key)?),
            "horizon" => self.horizon = Some(value.count(key)?),
            "control_horizon" => self.control_horizon = Some(value.count(key)?),
            "alpha" => self.alpha = Some(value.number(key)?),
            "max_iter" => {
                let v = value.number(key)?;
                if !(v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= f64::from(u32::MAX)) {
                    return Err(Error::InvalidParameter(format!(
                        "max_iter takes a whole number ≥ 0, got {v}"
                    )));
                }
                self.max_iter = Some(v as u32);
            }
            "clarabel_every_step" => self.clarabel_every_step = Some(value.boolean(key)?),
            "qp_solver" => self.qp_solver = Some(QpSolver::parse(value.text(key)?)?),
            "max_roll" => self.max_roll = Some(value.number(key)?),
            "max_pitch" => self.max_pitch = Some(value.number(key)?),
            "max_yaw_error" => self.max_yaw_error = Some(value.number(key)?),
            "pitch_guard" => self.pitch_guard = Some(value.number(key)?),
            _ => {
                return Err(crate::keywords::unknown(
                    "controller option",
                    key,
                    &CONTROLLER_KEYWORDS,
                ))
            }
        }
        Ok(())
    }

    /// Options from keyword overrides, validated.
    pub fn from_overrides(overrides: &[(String, crate::keywords::ParamValue)]) -> Result<Self> {
        let mut options = Self::default();
        for (key, value) in overrides {
            options.apply(key, value)?;
        }
        options.validate()?;
        Ok(options)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_are_validated() {
        let bad = [
            ControllerOptions {
                q: Some(-1.0),
                ..Default::default()
            },
            ControllerOptions {
                r: Some(f64::NAN),
                ..Default::default()
            },
            ControllerOptions {
                horizon: Some(0),
                ..Default::default()
            },
            ControllerOptions {
                horizon: Some(10),
                control_horizon: Some(20),
                ..Default::default()
            },
            ControllerOptions {
                alpha: Some(1.5),
                ..Default::default()
            },
            ControllerOptions {
                max_pitch: Some(0.0),
                ..Default::default()
            },
            ControllerOptions {
                max_yaw_error: Some(-0.5),
                ..Default::default()
            },
            ControllerOptions {
                max_yaw_error: Some(f64::INFINITY),
                ..Default::default()
            },
            ControllerOptions {
                pitch_guard: Some(std::f64::consts::FRAC_PI_2),
                ..Default::default()
            },
        ];
        for o in bad {
            assert!(
                matches!(o.validate(), Err(Error::InvalidParameter(_))),
                "{o:?}"
            );
        }
        let c = ControllerOptions {
            q: Some(5.0),
            horizon: Some(20),
            ..Default::default()
        }
        .resolve("nmpc", "helix")
        .unwrap();
        assert_eq!(c.weights.q, [5.0; 12]);
        assert_eq!(c.horizon, 20);
        assert_eq!(c.control_horizon, 20);
        assert!(matches!(
            ControllerOptions::default().resolve("mpc", "nowhere"),
            Err(Error::UnknownScenario(_))
        ));
    }
}
