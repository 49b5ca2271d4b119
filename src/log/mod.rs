//! Episode logging. A [`Recorder`] receives an episode's metadata once, then one [`Frame`]
//! per control step. [`NullRecorder`] does nothing and costs nothing; the rerun recorder
//! (cargo feature `rerun`, `RerunRecorder`) writes `.rrd` files for the rerun viewer or
//! streams to a running viewer; [`recorder`] picks one from a path or an address.

use std::path::Path;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::model::{QuadParams, State, Thrust};

#[cfg(feature = "rerun")]
pub mod blueprint;
#[cfg(feature = "rerun")]
pub mod rerun;
#[cfg(feature = "rerun")]
pub use self::rerun::RerunRecorder;

/// What is known about an episode before it runs.
pub struct EpisodeMeta<'a> {
    /// Scenario or task name.
    pub scenario: &'a str,
    /// Controller name, or `"policy"` for an environment episode.
    pub controller: &'a str,
    /// Seed of the episode.
    pub seed: u64,
    /// Plant parameters.
    pub params: &'a QuadParams,
    /// The full reference path (NED, m), sampled at the control rate.
    pub reference_path: &'a [Vector3<f64>],
}

/// One control step of an episode.
pub struct Frame<'a> {
    /// Step index (0 = the initial state).
    pub step: u64,
    /// Simulated time, s.
    pub t: f64,
    /// True public state.
    pub state: &'a State,
    /// Reference position now, NED, m.
    pub reference: &'a Vector3<f64>,
    /// Rotor thrusts applied from this state, N.
    pub thrust: &'a Thrust,
    /// Reward of the step taken from this state.
    pub reward: f64,
    /// Controller solve time for this step, s (`None` when no expert flies).
    pub solve_time: Option<f64>,
}

/// Receives an episode for logging. Small by design: begin, record, finish.
pub trait Recorder {
    /// Called once before the first frame.
    fn begin(&mut self, meta: &EpisodeMeta);
    /// Called once per control step.
    fn record(&mut self, frame: &Frame);
    /// Called once after the last frame; flushes output.
    fn finish(&mut self) -> Result<()>;
}

/// A recorder that records nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NullRecorder;

impl Recorder for NullRecorder {
    #[inline(always)]
    fn begin(&mut self, _meta: &EpisodeMeta) {}
    #[inline(always)]
    fn record(&mut self, _frame: &Frame) {}
    #[inline(always)]
    fn finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// One recorder per label, all writing to the `.rrd` file `path` or streaming to the viewer
/// at `address` (exactly one of the two), each recording named after its label.
pub fn recorders(
    path: Option<&Path>,
    address: Option<&str>,
    labels: &[String],
    manifest: bool,
) -> Result<Vec<Box<dyn Recorder + Send + Sync>>> {
    match (path, address) {
        (None, None) | (Some(_), Some(_)) => Err(Error::InvalidParameter(
            "give exactly one of an .rrd path and a rerun viewer address".into(),
        )),
        #[cfg(feature = "rerun")]
        (path, address) => {
            let first = match path {
                Some(p) => RerunRecorder::to_file_with(p, manifest)?,
                None => RerunRecorder::connect(address.unwrap_or_default())?,
            };
            Ok(labels
                .iter()
                .map(|l| {
                    Box::new(first.sharing().with_label(l.clone()))
                        as Box<dyn Recorder + Send + Sync>
                })
                .collect())
        }
        #[cfg(not(feature = "rerun"))]
        _ => {
            let _ = (labels, manifest);
            Err(Error::InvalidParameter(
                "cannot record: this build of rotorgym has no rerun support (cargo feature `rerun`)"
                    .into(),
            ))
        }
    }
}

/// Whether this build can record (cargo feature `rerun`).
pub const RERUN_ENABLED: bool = cfg!(feature = "rerun");

/// The recorder for an optional `.rrd` file `path` or viewer `address` (`host:port` or a
/// `rerun+http://host:port/proxy` URL; at most one of the two): a [`NullRecorder`] when
/// both are `None`, otherwise the rerun recorder. Without the `rerun` feature, asking for
/// a recording is an error. `manifest` chooses whether a file ends with rerun's chunk
/// index (see [`RerunRecorder::to_file_with`]).
pub fn recorder(
    path: Option<&Path>,
    address: Option<&str>,
    manifest: bool,
) -> Result<Box<dyn Recorder + Send + Sync>> {
    match (path, address) {
        (None, None) => Ok(Box::new(NullRecorder)),
        (Some(_), Some(_)) => Err(Error::InvalidParameter(
            "give either an .rrd path or a rerun viewer address, not both".into(),
        )),
        #[cfg(feature = "rerun")]
        (Some(p), None) => Ok(Box::new(RerunRecorder::to_file_with(p, manifest)?)),
        #[cfg(feature = "rerun")]
        (None, Some(a)) => Ok(Box::new(RerunRecorder::connect(a)?)),
        #[cfg(not(feature = "rerun"))]
        (p, a) => Err({
            let _ = manifest;
            Error::InvalidParameter(format!(
            "cannot record to {}: this build of rotorgym has no rerun support (cargo feature `rerun`)",
            p.map(|p| p.display().to_string())
                .or(a.map(str::to_string))
                .unwrap_or_default()
        ))
        }),
    }
}
