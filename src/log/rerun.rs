//! The rerun recorder (cargo feature `rerun`): writes episodes to an `.rrd` file or streams
//! them to a running rerun viewer. Files are written by the `rerun` crate 0.36.3 and open
//! with the matching viewer: `pip install rerun-sdk==0.36.3 && rerun file.rrd`.
//!
//! Each episode is its own recording (application id `rotorgym`, named
//! `"[<label> / ]<scenario> / <controller> / seed <seed> / episode <k>"`); a file holds
//! every episode a recorder (and the recorders [`RerunRecorder::sharing`] it) saw. Two timelines index every temporal row: `sim_time` (duration, s, the
//! time t_k = k Ts of the state) and `step` (sequence, k). One row per control step, logged
//! for the state the step starts from, so an episode of N steps has N rows per entity.
//!
//! # Entity paths
//!
//! | entity | archetype | when | content |
//! |---|---|---|---|
//! | `world` | ViewCoordinates | static | FRD axes = NED world: x north, y east, z down (m) |
//! | `world/reference/path` | LineStrips3D | static | the whole reference path, NED, m |
//! | `world/reference/point` | Points3D | per step | the reference position now, NED, m |
//! | `world/trail` | LineStrips3D | every 10 steps and the last | the flown path up to the step, NED, m |
//! | `world/quad` | Transform3D | per step | body pose: translation = position (NED, m), rotation = attitude (FRD body → NED world) |
//! | `world/quad/frame` | Boxes3D | static | the airframe box (`QuadParams::frame`, m), body FRD |
//! | `world/quad/rotors` | Points3D | static | rotor positions (`QuadParams::rotor_positions`), body FRD, m |
//! | `world/quad/thrust` | Arrows3D | per step (origins static) | one arrow per rotor along −z_body, 0.12 m per N |
//! | `plots/position/{x,y,z}` | Scalars | per step | position, NED, m |
//! | `plots/reference/{x,y,z}` | Scalars | per step | reference position, NED, m |
//! | `plots/euler/{phi,theta,psi}` | Scalars | per step | ZYX Euler angles, rad |
//! | `plots/thrust/{f1,f2,f3,f4}` | Scalars | per step | applied rotor thrusts, N |
//! | `plots/reward` | Scalars | per step | reward of the step |
//! | `plots/solve_time_ms` | Scalars | per step an expert flies | controller solve time, ms |
//! | `info` | TextDocument | static | scenario, controller, seed and plant parameters (markdown) |
//!
//! Rows are buffered in Rust and sent in columns every [`FILE_FLUSH_EVERY`] steps (files) or
//! [`VIEWER_FLUSH_EVERY`] steps (viewers) and at
//! [`Recorder::finish`], so recording costs a few vector pushes per step.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use ::rerun as rr;
use ::rerun::log::LogMsg;
use ::rerun::sink::{FileSink, LogSink, SinkFlushError};
use ::rerun::TimeColumn;
use nalgebra::UnitQuaternion;

use super::{EpisodeMeta, Frame, Recorder};
use crate::error::{Error, Result};
use crate::model::state::idx;

/// Application id of every recording.
pub const APPLICATION_ID: &str = "rotorgym";
/// Steps buffered before a batch is sent to a file (10 s of simulated time at 100 Hz):
/// few, large chunks are cheapest to write and to read.
pub const FILE_FLUSH_EVERY: usize = 1000;
/// Steps buffered before a batch is sent to a viewer (1 s of simulated time at 100 Hz), so
/// that a live view lags by about a second.
pub const VIEWER_FLUSH_EVERY: usize = 100;
/// The trail is logged every this many steps (and at the last one).
pub const TRAIL_EVERY: u64 = 10;
/// Thrust arrow length per newton of thrust, m/N.
pub const THRUST_ARROW_M_PER_N: f64 = 0.12;

/// Scalar series logged once per step, in the order of [`Pending::series`].
pub(super) const SERIES: [&str; 14] = [
    "plots/position/x",
    "plots/position/y",
    "plots/position/z",
    "plots/reference/x",
    "plots/reference/y",
    "plots/reference/z",
    "plots/euler/phi",
    "plots/euler/theta",
    "plots/euler/psi",
    "plots/thrust/f1",
    "plots/thrust/f2",
    "plots/thrust/f3",
    "plots/thrust/f4",
    "plots/reward",
];
pub(super) const SOLVE_TIME: &str = "plots/solve_time_ms";

/// Where recordings go.
#[derive(Clone)]
enum Target {
    /// One `.rrd` file shared by every episode; the footer is written when the last
    /// reference is dropped (with the recorder).
    File(Arc<FileSink>),
    /// A viewer's gRPC proxy URL.
    Viewer(String),
}

/// Forwards a recording's messages to the shared file sink.
struct SharedFile(Arc<FileSink>);

impl LogSink for SharedFile {
    fn send(&self, msg: LogMsg) {
        LogSink::send(self.0.as_ref(), msg);
    }

    fn flush_blocking(&self, timeout: Duration) -> std::result::Result<(), SinkFlushError> {
        LogSink::flush_blocking(self.0.as_ref(), timeout)
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

/// Rows not yet sent, in columns. Capacity is kept between batches.
#[derive(Default)]
struct Pending {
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
    fn reserve(&mut self, n: usize) {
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

    fn clear(&mut self) {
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
}

/// A [`Recorder`] that logs episodes for the rerun viewer (see the module docs for the
/// entity paths). Recording errors are kept and returned by [`Recorder::finish`].
pub struct RerunRecorder {
    target: Target,
    /// Whether the viewer layout has gone out on this target (shared by the recorders
    /// of one file or viewer, so that it is sent once).
    layout_sent: Arc<std::sync::atomic::AtomicBool>,
    rec: Option<rr::RecordingStream>,
    episodes: u64,
    flush_every: usize,
    label: Option<String>,
    pending: Pending,
    /// The flown path of the current episode, NED, m.
    trail: Vec<[f32; 3]>,
    /// The last recorded step and its time, to close the trail at finish.
    last: Option<(i64, f64)>,
    last_trail_step: Option<i64>,
    error: Option<Error>,
}

fn log_err(e: impl std::fmt::Display) -> Error {
    Error::Recording(e.to_string())
}

fn f32x3(v: &[f64]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// The viewer URL for `address`: a full `rerun+http://…/proxy` URL is kept, a bare
/// `host:port` becomes `rerun+http://host:port/proxy`.
fn viewer_url(address: &str) -> String {
    if address.contains("://") {
        address.to_string()
    } else {
        format!("rerun+http://{address}/proxy")
    }
}

impl RerunRecorder {
    /// Records to the `.rrd` file at `path` (created or truncated now). Every episode goes
    /// to this file; it is complete once the recorder is dropped.
    pub fn to_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::to_file_with(path, true)
    }

    /// [`RerunRecorder::to_file`], choosing whether the file ends with rerun's chunk
    /// manifest (its footer: an index entry of about 1 KiB per chunk, one chunk per entity
    /// and episode here, which rerun keeps in memory until the file closes). Very long
    /// recordings can leave it out (`manifest = false`) to keep memory flat; the file is
    /// then rerun's legacy layout, which the viewer reads by scanning it, and which
    /// `rerun rrd verify` accepts only after `rerun rrd optimize` has written the index.
    pub fn to_file_with(path: impl AsRef<Path>, manifest: bool) -> Result<Self> {
        let path = path.as_ref();
        let options = ::rerun::sink::FileSinkOptions {
            write_footer: manifest,
        };
        let sink = FileSink::with_options(path, options)
            .map_err(|e| Error::Recording(format!("cannot write {}: {e}", path.display())))?;
        Ok(Self::new(Target::File(Arc::new(sink))))
    }

    /// Streams to a running rerun viewer (`rerun` started beforehand; it listens on
    /// `127.0.0.1:9876` by default). `address` is `host:port` or a full
    /// `rerun+http://host:port/proxy` URL. Each episode opens its own connection; data
    /// reaches the viewer in batches of [`VIEWER_FLUSH_EVERY`] steps. With no viewer
    /// listening, each episode's end waits about 5 s for a connection and
    /// [`Recorder::finish`] returns the error.
    pub fn connect(address: &str) -> Result<Self> {
        let url = viewer_url(address);
        // Parse now so that a malformed address fails at construction, not at the first
        // episode.
        match url.parse::<rr::external::re_uri::RedapUri>() {
            Ok(rr::external::re_uri::RedapUri::Proxy(_)) => Ok(Self::new(Target::Viewer(url))),
            Ok(_) => Err(Error::InvalidParameter(format!(
                "rerun address {address:?} is not a viewer proxy URL (rerun+http://host:port/proxy)"
            ))),
            Err(e) => Err(Error::InvalidParameter(format!(
                "bad rerun address {address:?}: {e}"
            ))),
        }
    }

    fn new(target: Target) -> Self {
        Self {
            rec: None,
            layout_sent: Arc::default(),
            episodes: 0,
            flush_every: match target {
                Target::File(_) => FILE_FLUSH_EVERY,
                Target::Viewer(_) => VIEWER_FLUSH_EVERY,
            },
            label: None,
            pending: Pending::default(),
            trail: Vec::new(),
            last: None,
            last_trail_step: None,
            error: None,
            target,
        }
    }

    /// A second recorder writing to the same destination (the same file, or the same
    /// viewer), for recording several environments at once.
    pub fn sharing(&self) -> Self {
        let mut shared = Self::new(self.target.clone());
        shared.layout_sent = self.layout_sent.clone();
        shared
    }

    /// Prefixes recording names with `label` (e.g. `"env 3"`).
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// Number of episodes begun so far.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    fn keep(&mut self, result: Result<()>) {
        if let Err(e) = result {
            self.error.get_or_insert(e);
        }
    }

    fn open(&self, meta: &EpisodeMeta) -> Result<rr::RecordingStream> {
        let mut name = format!(
            "{} / {} / seed {} / episode {}",
            meta.scenario, meta.controller, meta.seed, self.episodes
        );
        if let Some(label) = &self.label {
            name = format!("{label} / {name}");
        }
        let builder = rr::RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_name(name)
            .enabled(true);
        match &self.target {
            Target::File(sink) => {
                let sinks: Vec<Box<dyn LogSink>> = vec![Box::new(SharedFile(sink.clone()))];
                builder.set_sinks(sinks).map_err(log_err)
            }
            Target::Viewer(url) => builder.connect_grpc_opts(url.clone()).map_err(log_err),
        }
    }

    fn log_static_scene(rec: &rr::RecordingStream, meta: &EpisodeMeta) -> Result<()> {
        let p = meta.params;
        rec.log_static("world", &rr::ViewCoordinates::FRD())
            .map_err(log_err)?;
        rec.log_static(
            "world/reference/path",
            &rr::LineStrips3D::new([meta.reference_path.iter().map(|v| f32x3(v.as_slice()))])
                .with_colors([rr::Color::from_rgb(120, 120, 120)])
                .with_radii([rr::Radius::new_ui_points(1.0)]),
        )
        .map_err(log_err)?;
        rec.log_static(
            "world/quad/frame",
            &rr::Boxes3D::from_half_sizes([f32x3(&p.frame.map(|v| 0.5 * v))])
                .with_colors([rr::Color::from_rgb(70, 130, 230)]),
        )
        .map_err(log_err)?;
        let rotors = p.rotor_positions().map(|r| f32x3(&r));
        rec.log_static(
            "world/quad/rotors",
            &rr::Points3D::new(rotors)
                .with_radii([rr::Radius::new_scene_units(0.04)])
                .with_labels(["1", "2", "3", "4"]),
        )
        .map_err(log_err)?;
        rec.log_static(
            "world/quad/thrust",
            &rr::Arrows3D::update_fields()
                .with_origins(rotors)
                .with_colors([rr::Color::from_rgb(240, 90, 40)]),
        )
        .map_err(log_err)?;
        rec.log_static(
            "world/reference/point",
            &rr::Points3D::update_fields()
                .with_radii([rr::Radius::new_scene_units(0.04)])
                .with_colors([rr::Color::from_rgb(40, 200, 80)]),
        )
        .map_err(log_err)?;
        rec.log_static(
            "world/trail",
            &rr::LineStrips3D::update_fields()
                .with_colors([rr::Color::from_rgb(230, 60, 60)])
                .with_radii([rr::Radius::new_ui_points(1.5)]),
        )
        .map_err(log_err)?;
        let text = format!(
            "# rotorgym episode\n\n\
             | field | value |\n|---|---|\n\
             | scenario | {} |\n| controller | {} |\n| seed | {} |\n\
             | mass | {} kg |\n| inertia | {:?} kg m² |\n| arm | {} m |\n\
             | yaw coefficient | {} m |\n| f_max | {} N |\n| gravity | {} m/s² |\n\
             | frame | {:?} m |\n| control period | {} s |\n| steps in reference | {} |\n",
            meta.scenario,
            meta.controller,
            meta.seed,
            p.mass,
            p.inertia,
            p.arm,
            p.yaw_coeff,
            p.f_max,
            p.gravity,
            p.frame,
            p.dt,
            meta.reference_path.len(),
        );
        rec.log_static("info", &rr::TextDocument::from_markdown(text))
            .map_err(log_err)?;
        Ok(())
    }

    /// Sends the buffered rows as columns.
    fn send_pending(&mut self) -> Result<()> {
        let Some(rec) = &self.rec else {
            return Ok(());
        };
        let p = &self.pending;
        if !p.step.is_empty() {
            let times = [
                TimeColumn::new_sequence("step", p.step.iter().copied()),
                TimeColumn::new_duration_secs("sim_time", p.t.iter().copied()),
            ];
            rec.send_columns(
                "world/quad",
                times.clone(),
                rr::Transform3D::update_fields()
                    .with_many_translation(p.translation.iter().copied())
                    .with_many_quaternion(
                        p.quaternion.iter().map(|q| rr::Quaternion::from_xyzw(*q)),
                    )
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
            rec.send_columns(
                "world/quad/thrust",
                times.clone(),
                rr::Arrows3D::update_fields()
                    .with_vectors(p.thrust.iter().copied())
                    .columns(std::iter::repeat_n(4, p.step.len()))
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
            rec.send_columns(
                "world/reference/point",
                times.clone(),
                rr::Points3D::update_fields()
                    .with_positions(p.reference.iter().copied())
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
            for (path, values) in SERIES.iter().zip(&p.series) {
                rec.send_columns(
                    *path,
                    times.clone(),
                    rr::Scalars::new(values.iter().copied())
                        .columns_of_unit_batches()
                        .map_err(log_err)?,
                )
                .map_err(log_err)?;
            }
        }
        if !p.solve_step.is_empty() {
            rec.send_columns(
                SOLVE_TIME,
                [
                    TimeColumn::new_sequence("step", p.solve_step.iter().copied()),
                    TimeColumn::new_duration_secs("sim_time", p.solve_t.iter().copied()),
                ],
                rr::Scalars::new(p.solve_ms.iter().copied())
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
        }
        if !p.trail_step.is_empty() {
            let trail = &self.trail;
            rec.send_columns(
                "world/trail",
                [
                    TimeColumn::new_sequence("step", p.trail_step.iter().copied()),
                    TimeColumn::new_duration_secs("sim_time", p.trail_t.iter().copied()),
                ],
                rr::LineStrips3D::update_fields()
                    .with_strips(
                        p.trail_len
                            .iter()
                            .map(|&n| rr::LineStrip3D::from(trail[..n].iter().copied())),
                    )
                    .columns_of_unit_batches()
                    .map_err(log_err)?,
            )
            .map_err(log_err)?;
        }
        self.pending.clear();
        Ok(())
    }

    fn push_trail_row(&mut self, step: i64, t: f64) {
        self.pending.trail_step.push(step);
        self.pending.trail_t.push(t);
        self.pending.trail_len.push(self.trail.len());
        self.last_trail_step = Some(step);
    }

    /// Ends the current episode: sends what is buffered and flushes the recording.
    fn end_episode(&mut self) -> Result<()> {
        if self.rec.is_none() {
            return Ok(());
        }
        if let Some((step, t)) = self.last {
            if self.last_trail_step != Some(step) {
                self.push_trail_row(step, t);
            }
        }
        let sent = self.send_pending();
        self.keep(sent);
        if let Some(rec) = self.rec.take() {
            // Dropping the stream hands everything to the sink. A file sink writes it out
            // when the recorder is dropped; a viewer connection is flushed now, so that a
            // dead viewer is reported.
            if matches!(self.target, Target::Viewer(_)) {
                let flushed = rec
                    .flush_with_timeout(Duration::from_secs(10))
                    .map_err(log_err);
                self.keep(flushed);
            }
        }
        self.pending.clear();
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl Recorder for RerunRecorder {
    fn begin(&mut self, meta: &EpisodeMeta) {
        if self.rec.is_some() {
            let ended = self.end_episode();
            self.keep(ended);
        }
        let opened = self.open(meta).and_then(|rec| {
            // The default layout goes with the first recording of a file or viewer
            // connection; the viewer applies it to every recording of the application.
            if !self
                .layout_sent
                .swap(true, std::sync::atomic::Ordering::Relaxed)
            {
                super::blueprint::send(&rec).map_err(log_err)?;
            }
            Self::log_static_scene(&rec, meta)?;
            Ok(rec)
        });
        self.episodes += 1;
        match opened {
            Ok(rec) => self.rec = Some(rec),
            Err(e) => {
                self.error.get_or_insert(e);
                return;
            }
        }
        self.pending.clear();
        self.pending
            .reserve(self.flush_every.min(meta.reference_path.len()));
        self.trail.clear();
        self.trail.reserve(meta.reference_path.len());
        self.last = None;
        self.last_trail_step = None;
    }

    fn record(&mut self, frame: &Frame) {
        if self.rec.is_none() {
            return;
        }
        let s = frame.state;
        let step = i64::try_from(frame.step).unwrap_or(i64::MAX);
        let position = f32x3(&s.as_slice()[idx::X..idx::X + 3]);
        let (phi, theta, psi) = (s[idx::PHI], s[idx::THETA], s[idx::PSI]);
        // nalgebra applies roll, then pitch, then yaw: R = Rz(psi) Ry(theta) Rx(phi), the
        // ZYX body → world rotation of `model::state::body_to_world`.
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        let p = &mut self.pending;
        p.step.push(step);
        p.t.push(frame.t);
        p.translation.push(position);
        p.quaternion
            .push([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
        for f in frame.thrust.iter() {
            p.thrust
                .push([0.0, 0.0, (-f * THRUST_ARROW_M_PER_N) as f32]);
        }
        p.reference.push(f32x3(frame.reference.as_slice()));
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
        for (series, v) in p.series.iter_mut().zip(values) {
            series.push(v);
        }
        if let Some(solve) = frame.solve_time {
            p.solve_step.push(step);
            p.solve_t.push(frame.t);
            p.solve_ms.push(solve * 1e3);
        }
        self.trail.push(position);
        if frame.step % TRAIL_EVERY == 0 {
            self.push_trail_row(step, frame.t);
        }
        self.last = Some((step, frame.t));
        if self.pending.step.len() >= self.flush_every {
            let sent = self.send_pending();
            self.keep(sent);
        }
    }

    fn finish(&mut self) -> Result<()> {
        let ended = self.end_episode();
        match self.error.take() {
            Some(e) => Err(e),
            None => ended,
        }
    }
}

impl Drop for RerunRecorder {
    fn drop(&mut self) {
        // An episode still open (an environment dropped without close) is sent; errors
        // have nowhere to go here.
        let _ = self.end_episode();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::state::body_to_world;

    #[test]
    fn quaternion_matches_body_to_world() {
        let (phi, theta, psi) = (0.3, -0.2, 1.1);
        let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
        let r = body_to_world(phi, theta, psi);
        assert!((q.to_rotation_matrix().matrix() - r).abs().max() < 1e-12);
    }

    #[test]
    fn records_episodes_to_a_file() {
        use crate::model::{QuadParams, State, Thrust};
        use nalgebra::Vector3;
        let dir = std::env::temp_dir().join(format!("rotorgym-rerun-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("unit.rrd");
        let params = QuadParams::default();
        let reference: Vec<Vector3<f64>> = (0..50)
            .map(|k| Vector3::new(0.01 * k as f64, 0.0, -1.0))
            .collect();
        let mut rec = RerunRecorder::to_file(&path).unwrap();
        for episode in 0..2u64 {
            rec.begin(&EpisodeMeta {
                scenario: "unit",
                controller: "none",
                seed: episode,
                params: &params,
                reference_path: &reference,
            });
            let state = State::zeros();
            let thrust = Thrust::from_element(params.hover_thrust());
            for k in 0..45u64 {
                rec.record(&Frame {
                    step: k,
                    t: k as f64 * params.dt,
                    state: &state,
                    reference: &reference[k as usize],
                    thrust: &thrust,
                    reward: 1.0,
                    solve_time: (episode == 0).then_some(1e-4),
                });
            }
            rec.finish().unwrap();
        }
        assert_eq!(rec.episodes(), 2);
        drop(rec);
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size > 1000, "{size} bytes");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn unwritable_path_is_an_error() {
        let err = RerunRecorder::to_file("/nonexistent-dir/x/y.rrd")
            .err()
            .unwrap();
        assert!(matches!(err, Error::Recording(_)), "{err}");
    }

    #[test]
    fn viewer_urls() {
        assert_eq!(
            viewer_url("127.0.0.1:9876"),
            "rerun+http://127.0.0.1:9876/proxy"
        );
        assert_eq!(
            viewer_url("rerun+http://host:1/proxy"),
            "rerun+http://host:1/proxy"
        );
        assert!(RerunRecorder::connect("not a url at all").is_err());
    }
}
