//! The per-step rows of an episode, buffered in columns and sent as rerun columns.

use ::rerun as rr;
use ::rerun::TimeColumn;
use nalgebra::UnitQuaternion;

use super::{f32x3, log_err, SERIES, SOLVE_TIME, THRUST_ARROW_M_PER_N, TRAIL_EVERY};
use crate::error::Result;
use crate::log::Frame;
use crate::model::state::idx;

/// Rows not yet sent, in columns. Capacity is kept between batches.
#[derive(Default)]
pub(super) struct Pending {
    step: Vec<i64>,
    t: Vec<f64>,
    translation: Vec<[f32; 3]>,
    quaternion: Vec<[f32; 4]>,
    /// Four body-frame thrust vectors per row.
    thrust: Vec<[f32; 3]>,
    reference: Vec<[f32; 3]>,
    series: [Vec<f64>; SERIES.len()],
    solve_step: Vec<i64>,
    solve_t: Vec<f64>,
    solve_ms: Vec<f64>,
    /// Rows that log the trail: step, time and trail length.
    trail_step: Vec<i64>,
    trail_t: Vec<f64>,
    trail_len: Vec<usize>,
}

impl Pending {
    /// Number of rows buffered.
    pub(super) fn len(&self) -> usize {
        self.step.len()
    }

    pub(super) fn reserve(&mut self, n: usize) {
        self.step.reserve(n);
        self.t.reserve(n);
        self.translation.reserve(n);
        self.quaternion.reserve(n);
        self.thrust.reserve(4 * n);
        self.reference.reserve(n);
        for s in &mut self.series {
            s.reserve(n);
        }
        self.solve_step.reserve(n);
        self.solve_t.reserve(n);
        self.solve_ms.reserve(n);
    }

    pub(super) fn clear(&mut self) {
        self.step.clear();
        self.t.clear();
        self.translation.clear();
        self.quaternion.clear();
        self.thrust.clear();
        self.reference.clear();
        for s in &mut self.series {
            s.clear();
        }
        self.solve_step.clear();
        self.solve_t.clear();
        self.solve_ms.clear();
        self.trail_step.clear();
        self.trail_t.clear();
        self.trail_len.clear();
    }

    /// Buffers the row of `frame`; returns its position (NED, m) for the trail.
    pub(super) fn push(&mut self, frame: &Frame) -> [f32; 3] {
        let s = frame.state;
        let step = i64::try_from(frame.step).unwrap_or(i64::MAX);
        let position = f32x3(&s.as_slice()[idx::X..idx::X + 3]);
        let (phi, theta, psi) = (s[idx::PHI], s[idx::THETA], s[idx::PSI]);
        // nalgebra applies roll, then pitch, then yaw: R = Rz(psi) Ry(theta) Rx(phi), the
        // ZYX body → world rotation of `model::state::body_to_world`.
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        self.step.push(step);
        self.t.push(frame.t);
        self.translation.push(position);
        self.quaternion
            .push([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
        for f in frame.thrust.iter() {
            self.thrust
                .push([0.0, 0.0, (-f * THRUST_ARROW_M_PER_N) as f32]);
        }
        self.reference.push(f32x3(frame.reference.as_slice()));
        let values = [
            s[idx::X],
            s[idx::X + 1],
            s[idx::X + 2],
            frame.reference[0],
            frame.reference[1],
            frame.reference[2],
            phi,
            theta,
            psi,
            frame.thrust[0],
            frame.thrust[1],
            frame.thrust[2],
            frame.thrust[3],
            frame.reward,
        ];
        for (series, v) in self.series.iter_mut().zip(values) {
            series.push(v);
        }
        if let Some(solve) = frame.solve_time {
            self.solve_step.push(step);
            self.solve_t.push(frame.t);
            self.solve_ms.push(solve * 1e3);
        }
        position
    }

    /// Whether the trail is logged at `step` (every [`TRAIL_EVERY`] steps).
    pub(super) fn is_trail_step(step: u64) -> bool {
        step % TRAIL_EVERY == 0
    }

    /// Buffers a trail row: the first `len` points of the trail, at `step` and `t`.
    pub(super) fn push_trail(&mut self, step: i64, t: f64, len: usize) {
        self.trail_step.push(step);
        self.trail_t.push(t);
        self.trail_len.push(len);
    }

    /// Sends the buffered rows as columns (`trail`: the flown path so far).
    pub(super) fn send(&self, rec: &rr::RecordingStream, trail: &[[f32; 3]]) -> Result<()> {
        if !self.step.is_empty() {
            self.send_rows(rec)?;
        }
        if !self.solve_step.is_empty() {
            rec.send_columns(
                SOLVE_TIME,
                times(&self.solve_step, &self.solve_t),
                rr::Scalars::new(self.solve_ms.iter().copied())
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
        }
        if !self.trail_step.is_empty() {
            rec.send_columns(
                "world/trail",
                times(&self.trail_step, &self.trail_t),
                rr::LineStrips3D::update_fields()
                    .with_strips(
                        self.trail_len
                            .iter()
                            .map(|&n| rr::LineStrip3D::from(trail[..n].iter().copied())),
                    )
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
        }
        Ok(())
    }

    /// The rows of every step: pose, thrust arrows, reference point and the scalar series.
    fn send_rows(&self, rec: &rr::RecordingStream) -> Result<()> {
        let times = times(&self.step, &self.t);
        rec.send_columns(
            "world/quad",
            times.clone(),
            rr::Transform3D::update_fields()
                .with_many_translation(self.translation.iter().copied())
                .with_many_quaternion(
                    self.quaternion
                        .iter()
                        .map(|q| rr::Quaternion::from_xyzw(*q)),
                )
                .columns_of_unit_batches()
                .map_err(log_err)?,
        )
        .map_err(log_err)?;
        rec.send_columns(
            "world/quad/thrust",
            times.clone(),
            rr::Arrows3D::update_fields()
                .with_vectors(self.thrust.iter().copied())
                .columns(std::iter::repeat_n(4, self.step.len()))
                .map_err(log_err)?,
        )
        .map_err(log_err)?;
        rec.send_columns(
            "world/reference/point",
            times.clone(),
            rr::Points3D::update_fields()
                .with_positions(self.reference.iter().copied())
                .columns_of_unit_batches()
                .map_err(log_err)?,
        )
        .map_err(log_err)?;
        for (path, values) in SERIES.iter().zip(&self.series) {
            rec.send_columns(
                *path,
                times.clone(),
                rr::Scalars::new(values.iter().copied())
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
        }
        Ok(())
    }
}

/// The two timelines of a set of rows: `step` (sequence) and `sim_time` (duration, s).
fn times(step: &[i64], t: &[f64]) -> [TimeColumn; 2] {
    [
        TimeColumn::new_sequence("step", step.iter().copied()),
        TimeColumn::new_duration_secs("sim_time", t.iter().copied()),
    ]
}
