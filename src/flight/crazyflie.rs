//! The Crazyflie firmware's PID flight controller (`inner_loop="crazyflie"`): its attitude
//! and rate PIDs, its legacy mixer, its motor-command cap and its battery-compensated
//! thrust mapping, as in bitcraze/crazyflie-firmware release 2026.08:
//!
//! - `src/modules/src/controller/controller_pid.c` (`controllerPid`): at `ATTITUDE_RATE`
//!   (500 Hz) the yaw set point integrates the yaw-rate command (`modeVelocity`), the
//!   attitude PIDs turn Euler-angle errors into rate set points, roll and pitch rate set
//!   points are overwritten by the command in rate mode, and the rate PIDs turn rate errors
//!   into int16 roll, pitch and yaw commands;
//! - `src/modules/src/controller/attitude_pid_controller.c` and `src/utils/src/pid.c`
//!   (`pidUpdate`): P on the error, D on the measurement (no derivative kick), I clamped to
//!   its integration limit, the yaw-angle error wrapped to ±180°, no filters
//!   (`ATTITUDE_LPF_ENABLE`, `ATTITUDE_RATE_LPF_ENABLE` false), outputs saturated to
//!   ±32767 (`saturateSignedInt16`);
//! - `src/modules/src/power_distribution_quadrotor.c` (`powerDistributionLegacy`,
//!   `powerDistributionCap`): each motor gets thrust ± roll/2 ± pitch/2 ± yaw, all four are
//!   lowered together by what the largest exceeds 65535, none goes below 0 (idle thrust 0);
//! - `src/drivers/src/motors.c` (`motorsCompensateBatteryVoltage`, on by default through
//!   `CONFIG_ENABLE_THRUST_BAT_COMPENSATED`): a motor command c ∈ [0, 65535] asks for the
//!   thrust c / 65535 · `THRUST_MAX` (N), and a motor asked for less than `THRUST_MIN` is
//!   stopped;
//! - `src/modules/src/crtp_commander_rpyt.c`: a thrust set point below 1000 stops the motors
//!   (`MIN_THRUST`), one above 60000 is held at 60000 (`MAX_THRUST`).
//!
//! The default gains are the `PID_*` defines of `src/platform/interface/
//! platform_defaults_cf2.h` (Crazyflie 2.x) and `platform_defaults_cf21bl.h` (2.1 Brushless).
//!
//! Frames: the firmware works in a body frame x forward, y left, z up, with the legacy pitch
//! and yaw-rate sign flips (`-gyro.y`, `control->yaw = -yawOutput`); every PID is odd in its
//! inputs, so the same loop written in the FRD body frame used here (p, q, r; roll, pitch,
//! yaw of the ZYX Euler angles of body FRD → world NED) gives the same motor commands. The
//! mixer's signs are those of each rotor's roll, pitch and yaw moment in the allocation
//! matrix, which for the X layout are the firmware's.

use nalgebra::{UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::model::{QuadParams, RotorLayout, Thrust};

use super::command::{InnerLoopGains, LoopVariation, RotorCommand};

/// Largest motor command (the firmware's `UINT16_MAX`): the thrust `THRUST_MAX`.
pub const MOTOR_COMMAND_MAX: f64 = 65535.0;
/// Thrust set points below this stop the motors (`MIN_THRUST` of the legacy commander).
pub const SETPOINT_THRUST_MIN: f64 = 1000.0;
/// Thrust set points above this are held at it (`MAX_THRUST` of the legacy commander).
pub const SETPOINT_THRUST_MAX: f64 = 60000.0;
/// Saturation of the roll, pitch and yaw commands (`saturateSignedInt16`).
const INT16_LIMIT: f64 = 32767.0;

/// One PID of the firmware, in its units: gains per degree (or degree per second) of error,
/// output in motor-command units (rate PIDs) or degrees per second (attitude PIDs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain (`kp`).
    pub kp: f64,
    /// Integral gain (`ki`), per second.
    pub ki: f64,
    /// Derivative gain (`kd`), seconds, on the measurement.
    pub kd: f64,
    /// Bound of the integral of the error (`*_INTEGRATION_LIMIT`), error units × s.
    pub integration_limit: f64,
}

impl PidGains {
    const fn new(kp: f64, ki: f64, kd: f64, integration_limit: f64) -> Self {
        Self {
            kp,
            ki,
            kd,
            integration_limit,
        }
    }

    /// These gains with kp, ki and kd × `s`, and kd also × `damping`.
    fn scaled(&self, s: f64, damping: f64) -> Self {
        Self {
            kp: self.kp * s,
            ki: self.ki * s,
            kd: self.kd * s * damping,
            integration_limit: self.integration_limit,
        }
    }
}

/// The Crazyflie firmware's controller settings: the rate PIDs (`pid_rate.*`), the attitude
/// PIDs (`pid_attitude.*`), each as [roll, pitch, yaw], the loop rate and the thrust mapping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrazyflieGains {
    /// Rate PIDs: error in deg/s, output in motor-command units.
    pub rate: [PidGains; 3],
    /// Attitude PIDs: error in degrees, output a rate set point in deg/s.
    pub attitude: [PidGains; 3],
    /// Rate of the attitude and rate loops (`ATTITUDE_RATE`), Hz.
    pub loop_rate: f64,
    /// Thrust of a motor at command 65535 (`THRUST_MAX`), N.
    pub thrust_max: f64,
    /// Thrust below which a motor is stopped (`THRUST_MIN`), N. A jump of the controller's
    /// output (19 % of hover on the cf2x): two flights that cross it one substep's error
    /// apart can part by centimetres, so the physics accuracy contract is held with it at 0
    /// (docs/physics.md, the firmware loop).
    pub thrust_min: f64,
}

impl CrazyflieGains {
    /// `platform_defaults_cf2.h` of release 2026.08 (Crazyflie 2.x, 2.1+ propellers, battery
    /// compensation on).
    pub const CF2: Self = Self {
        rate: [
            PidGains::new(250.0, 500.0, 2.5, 33.3),
            PidGains::new(250.0, 500.0, 2.5, 33.3),
            PidGains::new(120.0, 16.7, 0.0, 166.7),
        ],
        attitude: [
            PidGains::new(6.0, 3.0, 0.0, 20.0),
            PidGains::new(6.0, 3.0, 0.0, 20.0),
            PidGains::new(6.0, 1.0, 0.35, 360.0),
        ],
        loop_rate: 500.0,
        thrust_max: 0.12,
        thrust_min: 0.012817578393224994,
    };

    /// `platform_defaults_cf21bl.h` of release 2026.08 (Crazyflie 2.1 Brushless).
    pub const CF21BL: Self = Self {
        rate: [
            PidGains::new(200.0, 400.0, 2.5, 33.3),
            PidGains::new(200.0, 400.0, 2.5, 33.3),
            PidGains::new(120.0, 16.7, 0.0, 166.7),
        ],
        attitude: Self::CF2.attitude,
        loop_rate: 500.0,
        thrust_max: 0.2,
        thrust_min: 0.02136263065537499,
    };

    /// Refuses non-finite or negative gains, a non-positive loop rate and a thrust mapping
    /// without 0 ≤ `thrust_min` < `thrust_max`.
    pub fn validate(&self) -> Result<()> {
        let pids = self.rate.iter().chain(self.attitude.iter());
        if pids
            .flat_map(|g| [g.kp, g.ki, g.kd, g.integration_limit])
            .any(|v| !(v.is_finite() && v >= 0.0))
        {
            return Err(Error::InvalidParameter(format!(
                "the crazyflie loop's PID gains must be finite and ≥ 0, got {self:?}"
            )));
        }
        if !(self.loop_rate.is_finite() && self.loop_rate > 0.0) {
            return Err(Error::InvalidParameter(format!(
                "the crazyflie loop rate must be positive (Hz), got {}",
                self.loop_rate
            )));
        }
        let (lo, hi) = (self.thrust_min, self.thrust_max);
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
            return Err(Error::InvalidParameter(format!(
                "the crazyflie thrust mapping needs 0 ≤ thrust_min < thrust_max (N), got \
                 [{lo}, {hi}]"
            )));
        }
        Ok(())
    }

    /// The firmware thrust set point (0..=60000) of a collective thrust `collective` (N):
    /// the motor command 65535 · T / (4 `THRUST_MAX`), rounded, then the legacy
    /// commander's rule (below 1000: 0, the motors stop; above 60000: 60000).
    pub fn thrust_setpoint(&self, collective: f64) -> f64 {
        let raw = (collective / (4.0 * self.thrust_max) * MOTOR_COMMAND_MAX)
            .round()
            .clamp(0.0, MOTOR_COMMAND_MAX);
        if raw.is_nan() || raw < SETPOINT_THRUST_MIN {
            0.0
        } else {
            raw.min(SETPOINT_THRUST_MAX)
        }
    }
}

/// What the firmware's controller remembers between its updates, for one quadrotor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CrazyflieMemory {
    /// Integrals of the rate errors, deg.
    rate_integral: [f64; 3],
    /// Rates at the previous update, deg/s (the D terms' last measurement).
    rate_previous: [f64; 3],
    /// Integrals of the attitude errors, deg·s.
    attitude_integral: [f64; 3],
    /// Roll, pitch and yaw at the previous update, deg.
    attitude_previous: [f64; 3],
    /// Yaw set point, deg in (−180, 180] (`attitudeDesired.yaw`).
    yaw_setpoint: f64,
    /// Whether the PIDs hold a previous update (false right after a reset or a stop).
    running: bool,
}

impl CrazyflieMemory {
    /// Integrals of the roll, pitch and yaw rate errors, deg (the rate PIDs' I state).
    pub fn rate_integral(&self) -> [f64; 3] {
        self.rate_integral
    }

    /// Integrals of the roll, pitch and yaw angle errors, deg·s (the attitude PIDs' I state).
    pub fn attitude_integral(&self) -> [f64; 3] {
        self.attitude_integral
    }

    /// The yaw set point, deg in [−180, 180]; None while the controller is not running (it
    /// then starts from the yaw it measures at its next update).
    pub fn yaw_setpoint(&self) -> Option<f64> {
        self.running.then_some(self.yaw_setpoint)
    }
}

/// The firmware's controller for one airframe: its gains and the mixer signs of the
/// nominal plant's rotors.
#[derive(Clone, Debug, PartialEq)]
pub struct CrazyflieLoop {
    gains: CrazyflieGains,
    /// Sign of each rotor's roll, pitch and yaw moment: [axis][rotor].
    mixer: [[f64; 4]; 3],
}

/// Wraps an angle in degrees into [−180, 180] (the firmware's `capAngle` and the yaw-error
/// wrap of `pidUpdate`).
fn wrap_degrees(a: f64) -> f64 {
    if !(-180.0..=180.0).contains(&a) {
        a - 360.0 * ((a + 180.0) / 360.0).floor()
    } else {
        a
    }
}

/// One `pidUpdate` of release 2026.08 at loop period `dt` (s): P on `error`, D on the
/// change of `measured` since `previous`, the integral clamped; `wrap` for the yaw angle.
fn pid_update(
    g: &PidGains,
    error: f64,
    measured: f64,
    previous: f64,
    integral: &mut f64,
    dt: f64,
    wrap: bool,
) -> f64 {
    let error = if wrap { wrap_degrees(error) } else { error };
    let mut delta = -(measured - previous);
    if wrap {
        delta = wrap_degrees(delta);
    }
    *integral = (*integral + error * dt).clamp(-g.integration_limit, g.integration_limit);
    g.kp * error + g.kd * delta / dt + g.ki * *integral
}

/// `saturateSignedInt16`: truncation toward zero into ±32767.
fn saturate_int16(v: f64) -> f64 {
    v.clamp(-INT16_LIMIT, INT16_LIMIT).trunc()
}

impl CrazyflieLoop {
    /// The firmware's controller on the nominal plant `params` (X layout only: the legacy
    /// mixer is the X mixer).
    pub fn new(params: &QuadParams, gains: &CrazyflieGains) -> Result<Self> {
        gains.validate()?;
        if params.layout != RotorLayout::X {
            return Err(Error::InvalidParameter(
                "inner_loop=\"crazyflie\" needs the X rotor layout (the firmware's legacy \
                 mixer); this airframe has the plus layout"
                    .into(),
            ));
        }
        let a = params.allocation();
        let mixer = std::array::from_fn(|axis| std::array::from_fn(|i| a[(axis + 1, i)].signum()));
        Ok(Self {
            gains: *gains,
            mixer,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &CrazyflieGains {
        &self.gains
    }

    /// The firmware's loops seen as rotorgym's ([`InnerLoopGains`]) on the nominal plant
    /// `params`, for the experts' inverse: the rate PIDs' P and D terms as feedback of the
    /// rate error and of the angular acceleration, K_p = kp · (180/π) · G / I (1/s) and
    /// K_d = kd · (180/π) · G / I, where G (N·m per command unit) is the moment one unit of
    /// the axis' command gives through the mixer (half a unit per rotor for roll and pitch,
    /// a whole one for yaw, at 65535 ↔ `THRUST_MAX`) and I the axis' inertia; the attitude
    /// P gain of roll and pitch as the attitude gain (1/s). The integral terms, the yaw-angle
    /// loop of the yaw-rate command and the int16 saturation are left out.
    pub fn equivalent_gains(&self, params: &QuadParams) -> InnerLoopGains {
        let a = params.allocation();
        let unit = self.gains.thrust_max / MOTOR_COMMAND_MAX;
        let per_axis = |axis: usize| -> (f64, f64) {
            let share = if axis == 2 { 1.0 } else { 0.5 };
            let lever: f64 = (0..4).map(|i| a[(axis + 1, i)].abs()).sum();
            let g = share * unit * lever / params.inertia[axis] * (180.0 / std::f64::consts::PI);
            let pid = &self.gains.rate[axis];
            (pid.kp * g, pid.kd * g)
        };
        let axes = [per_axis(0), per_axis(1), per_axis(2)];
        InnerLoopGains {
            rate: axes.map(|(p, _)| p),
            rate_damping: axes.map(|(_, d)| d),
            attitude: self.gains.attitude[0].kp,
        }
    }

    /// One update of the controller: the rotor thrusts (N, on the nominal scale) for
    /// `command` at `attitude` (body FRD → world NED) and gyro `rates` (rad/s, FRD), with
    /// the PIDs' gains varied by `variation` (the rate PIDs' × `rate_gain_scale`, their kd
    /// also × `rate_damping_scale`, the attitude PIDs' × `attitude_gain_scale`, the yaw-rate
    /// command to a yaw set point or, with `yaw_rate_loop` = 1, straight to the yaw-rate PID;
    /// its loop rate is not used here) and loop period `dt` (s).
    ///
    /// The PIDs start (after a reset, or after the motors were stopped) from zero integrals
    /// and the current measurement as the previous one, and the yaw set point from the
    /// current yaw: a Crazyflie already flying level, with no derivative kick.
    pub fn update(
        &self,
        command: &RotorCommand,
        attitude: &UnitQuaternion<f64>,
        rates: &Vector3<f64>,
        memory: &mut CrazyflieMemory,
        variation: &LoopVariation,
        dt: f64,
    ) -> Thrust {
        let (collective, rate_command, angle_command, yaw_rate) = match *command {
            RotorCommand::Thrust(f) => return f,
            RotorCommand::Rates {
                collective,
                rates: r,
            } => (collective, Some([r.x, r.y]), None, r.z),
            RotorCommand::Attitude {
                collective,
                roll,
                pitch,
                yaw_rate,
            } => (collective, None, Some([roll, pitch]), yaw_rate),
        };
        let gyro = rates.map(f64::to_degrees);
        let (roll, pitch, yaw) = attitude.euler_angles();
        let angles = [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()];
        let thrust = self.gains.thrust_setpoint(collective);
        if thrust == 0.0 || !gyro.iter().chain(angles.iter()).all(|v| v.is_finite()) {
            memory.running = false;
            return Thrust::zeros();
        }
        if !memory.running {
            *memory = CrazyflieMemory {
                rate_previous: gyro.into(),
                attitude_previous: angles,
                yaw_setpoint: angles[2],
                running: true,
                ..CrazyflieMemory::default()
            };
        }
        let yaw_rate = yaw_rate.to_degrees();
        let rate_yaw = variation.yaw_rate_loop == 1.0;
        memory.yaw_setpoint = if rate_yaw {
            // The yaw-angle PID then sees no error; the rate PID gets the command below.
            angles[2]
        } else {
            wrap_degrees(memory.yaw_setpoint + yaw_rate * dt)
        };
        let desired_angles = match angle_command {
            Some([r, p]) => [r.to_degrees(), p.to_degrees(), memory.yaw_setpoint],
            None => [angles[0], angles[1], memory.yaw_setpoint],
        };
        let mut rate_setpoint = [0.0; 3];
        for k in 0..3 {
            let g = self.gains.attitude[k].scaled(variation.attitude_gain_scale, 1.0);
            rate_setpoint[k] = pid_update(
                &g,
                desired_angles[k] - angles[k],
                angles[k],
                memory.attitude_previous[k],
                &mut memory.attitude_integral[k],
                dt,
                k == 2,
            );
        }
        if let Some([p, q]) = rate_command {
            rate_setpoint[0] = p.to_degrees();
            rate_setpoint[1] = q.to_degrees();
        }
        if rate_yaw {
            rate_setpoint[2] = yaw_rate;
        }
        let mut out = [0.0; 3];
        for k in 0..3 {
            let g =
                self.gains.rate[k].scaled(variation.rate_gain_scale, variation.rate_damping_scale);
            out[k] = saturate_int16(pid_update(
                &g,
                rate_setpoint[k] - gyro[k],
                gyro[k],
                memory.rate_previous[k],
                &mut memory.rate_integral[k],
                dt,
                false,
            ));
        }
        memory.rate_previous = gyro.into();
        memory.attitude_previous = angles;
        self.mix(thrust, &out)
    }

    /// `powerDistributionLegacy`, `powerDistributionCap` and the battery-compensated
    /// mapping: thrust set point and int16 roll, pitch, yaw commands → rotor thrusts (N).
    fn mix(&self, thrust: f64, out: &[f64; 3]) -> Thrust {
        let (r, p, y) = ((out[0] / 2.0).trunc(), (out[1] / 2.0).trunc(), out[2]);
        let m = self.mixer;
        let uncapped: [f64; 4] =
            std::array::from_fn(|i| (thrust + m[0][i] * r + m[1][i] * p + m[2][i] * y).trunc());
        let highest = uncapped.iter().copied().fold(0.0, f64::max);
        let reduction = (highest - MOTOR_COMMAND_MAX).max(0.0);
        let g = &self.gains;
        Thrust::from_fn(|i, _| {
            let command = (uncapped[i] - reduction).max(0.0);
            let f = command / MOTOR_COMMAND_MAX * g.thrust_max;
            if f < g.thrust_min {
                0.0
            } else {
                f
            }
        })
    }
}
