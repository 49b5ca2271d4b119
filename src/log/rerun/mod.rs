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
use ::rerun::sink::LogSink;

use self::file::{Forward, RrdFile};
use self::rows::Pending;
use super::{EpisodeMeta, Frame, Recorder};
use crate::error::{Error, Result};

mod file;
mod rows;
mod scene;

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
    File(Arc<RrdFile>),
    /// A viewer's gRPC proxy URL.
    Viewer(String),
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
    /// and episode here). The manifest of an episode is held in memory while the episode
    /// runs and then spilled to a temporary file beside the recording until the file
    /// closes, so memory stays flat either way. Leaving it out (`manifest = false`) makes
    /// the file about a quarter smaller; it is then rerun's legacy layout, which the viewer
    /// reads by scanning it, and which `rerun rrd verify` accepts only after
    /// `rerun rrd optimize` has written the index.
    pub fn to_file_with(path: impl AsRef<Path>, manifest: bool) -> Result<Self> {
        let path = path.as_ref();
        let file = RrdFile::create(path, manifest)
            .map_err(|e| Error::Recording(format!("cannot write {}: {e}", path.display())))?;
        Ok(Self::new(Target::File(Arc::new(file))))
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

    /// Waits until the file's writer has written (and flushed to the OS) everything the
    /// episodes that ended so far logged, for up to `timeout`. A no-op for viewers, whose
    /// episodes are flushed as they end.
    pub fn flush(&self, timeout: Duration) -> Result<()> {
        match &self.target {
            Target::File(file) => file.flush_blocking(timeout).map_err(log_err),
            Target::Viewer(_) => Ok(()),
        }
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
            Target::File(file) => {
                let sinks: Vec<Box<dyn LogSink>> = vec![Box::new(Forward::new(file.clone()))];
                builder.set_sinks(sinks).map_err(log_err)
            }
            Target::Viewer(url) => builder.connect_grpc_opts(url.clone()).map_err(log_err),
        }
    }

    /// Sends the buffered rows as columns.
    fn send_pending(&mut self) -> Result<()> {
        if let Some(rec) = &self.rec {
            self.pending.send(rec, &self.trail)?;
        }
        self.pending.clear();
        Ok(())
    }

    fn push_trail_row(&mut self, step: i64, t: f64) {
        self.pending.push_trail(step, t, self.trail.len());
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
            // Dropping the stream hands everything to the sink: the file's writer thread
            // writes it (and files the episode's manifest) while the next episode runs,
            // and reports write errors at a later episode's end; a viewer connection is
            // flushed now, so that a dead viewer is reported.
            match &self.target {
                Target::Viewer(_) => {
                    let flushed = rec
                        .flush_with_timeout(Duration::from_secs(10))
                        .map_err(log_err);
                    self.keep(flushed);
                }
                Target::File(file) => {
                    drop(rec);
                    if let Some(e) = file.error() {
                        self.keep(Err(Error::Recording(e)));
                    }
                }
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
            scene::log_static_scene(&rec, meta)?;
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
        let position = self.pending.push(frame);
        let step = i64::try_from(frame.step).unwrap_or(i64::MAX);
        self.trail.push(position);
        if Pending::is_trail_step(frame.step) {
            self.push_trail_row(step, frame.t);
        }
        self.last = Some((step, frame.t));
        if self.pending.len() >= self.flush_every {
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
mod tests;
