//! `NativeBatchEnv`: the batched environment, writing into numpy arrays with the GIL
//! released during the step.
//!
//! Every call returns arrays that nothing else refers to: either new ones, or the arrays of
//! an earlier call that Python has dropped since (their reference count is back to the one
//! this object keeps). Reusing them saves a large batch from mapping fresh pages for
//! ~10 MB of rows on every step (N = 16384), and cannot change an array Python can still
//! see: a view, a memoryview, a tensor made with `torch.from_numpy` or a stored reference
//! each keep the count above one, and such an array is never written again.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::{config_for, to_py_err};
use crate::env::batch::{N_PLANT, N_TERMS};
use crate::env::{BatchEnv, BatchOutput, OBS_DIM};
use crate::model::state::state_from_slice;

/// N quadrotor environments stepped together in Rust.
#[pyclass(module = "rotorgym._native")]
pub struct NativeBatchEnv {
    pub(super) inner: BatchEnv,
    /// Output arrays of the last [`SPARE_SETS`] whole-batch calls, reused once Python has
    /// dropped them.
    spare: Vec<KeptArrays>,
}

/// How many earlier calls' arrays are kept for reuse: two, so that a loop that holds one
/// step's results while it takes the next (`obs, ... = env.step(policy(obs))`) reuses the
/// step before's.
const SPARE_SETS: usize = 2;

/// Defines [`Arrays`] (the output arrays of one batch call, new or reused) and
/// [`KeptArrays`] (the same arrays held between calls) from one list of fields, with the
/// conversions between them.
macro_rules! output_arrays {
    ($($field:ident: $ty:ty),* $(,)?) => {
        /// The output arrays of one batch call (new, or reused from [`KeptArrays`]).
        struct Arrays<'py> {
            $($field: Bound<'py, $ty>,)*
            /// Measured states, only where sensor noise is on.
            measurement: Option<Bound<'py, PyArray2<f64>>>,
        }

        /// [`Arrays`] held between calls.
        struct KeptArrays {
            $($field: Py<$ty>,)*
            measurement: Option<Py<PyArray2<f64>>>,
        }

        impl KeptArrays {
            fn bind<'py>(&self, py: Python<'py>) -> Arrays<'py> {
                Arrays {
                    $($field: self.$field.bind(py).clone(),)*
                    measurement: self.measurement.as_ref().map(|m| m.bind(py).clone()),
                }
            }

            fn handles(&self) -> impl Iterator<Item = &Py<PyAny>> {
                [$(self.$field.as_any(),)*]
                    .into_iter()
                    .chain(self.measurement.as_ref().map(|m| m.as_any()))
            }
        }

        impl Arrays<'_> {
            /// Handles on these arrays, to be kept for a later call.
            fn kept(&self) -> KeptArrays {
                KeptArrays {
                    $($field: self.$field.clone().unbind(),)*
                    measurement: self.measurement.as_ref().map(|m| m.clone().unbind()),
                }
            }
        }
    };
}

output_arrays! {
    obs: PyArray2<f32>,
    reward: PyArray1<f64>,
    terminated: PyArray1<bool>,
    truncated: PyArray1<bool>,
    state: PyArray2<f64>,
    t: PyArray1<f64>,
    reference: PyArray2<f64>,
    thrust: PyArray2<f64>,
    terms: PyArray2<f64>,
    quaternion: PyArray2<f64>,
    rotor_speed: PyArray2<f64>,
    plant: PyArray2<f32>,
}

impl KeptArrays {
    /// Whether this object holds the only reference to every array, and all are writeable.
    fn reusable(&self, py: Python<'_>) -> bool {
        self.handles().all(|a| {
            let a = a.bind(py);
            a.get_refcnt() == 1
                && a.cast::<numpy::PyUntypedArray>().is_ok_and(|u| {
                    // SAFETY: a live numpy array's object; only its flags are read.
                    let flags = unsafe { (*u.as_array_ptr()).flags };
                    flags & numpy::npyffi::NPY_ARRAY_WRITEABLE != 0
                })
        })
    }
}

impl<'py> Arrays<'py> {
    /// Arrays for `n` rows: a kept set that Python no longer refers to, or new ones. Only
    /// whole-batch calls are kept, so every kept set has this batch's shapes.
    fn take(
        py: Python<'py>,
        spare: &mut Vec<KeptArrays>,
        n: usize,
        with_measurement: bool,
    ) -> Self {
        match spare.iter().position(|s| s.reusable(py)) {
            Some(k) => spare.remove(k).bind(py),
            None => Self::new(py, n, with_measurement),
        }
    }

    fn new(py: Python<'py>, n: usize, with_measurement: bool) -> Self {
        // SAFETY: the arrays are left uninitialized (a large batch would otherwise spend a
        // memset on every step); every batch step and reset writes every element of every
        // row before the arrays reach Python, and on an error they are dropped unread.
        unsafe {
            Self {
                obs: PyArray2::new(py, [n, OBS_DIM], false),
                reward: PyArray1::new(py, n, false),
                terminated: PyArray1::new(py, n, false),
                truncated: PyArray1::new(py, n, false),
                state: PyArray2::new(py, [n, 12], false),
                t: PyArray1::new(py, n, false),
                reference: PyArray2::new(py, [n, 3], false),
                thrust: PyArray2::new(py, [n, 4], false),
                terms: PyArray2::new(py, [n, N_TERMS], false),
                quaternion: PyArray2::new(py, [n, 4], false),
                rotor_speed: PyArray2::new(py, [n, 4], false),
                plant: PyArray2::new(py, [n, N_PLANT], false),
                measurement: with_measurement.then(|| PyArray2::new(py, [n, 12], false)),
            }
        }
    }

    /// Runs `f` on the arrays' memory with the GIL released.
    fn fill(
        &self,
        py: Python<'py>,
        f: impl FnOnce(&mut BatchOutput) -> crate::Result<()> + Send,
    ) -> PyResult<()> {
        let mut obs = self.obs.readwrite();
        let mut reward = self.reward.readwrite();
        let mut terminated = self.terminated.readwrite();
        let mut truncated = self.truncated.readwrite();
        let mut state = self.state.readwrite();
        let mut t = self.t.readwrite();
        let mut reference = self.reference.readwrite();
        let mut thrust = self.thrust.readwrite();
        let mut terms = self.terms.readwrite();
        let mut quaternion = self.quaternion.readwrite();
        let mut rotor_speed = self.rotor_speed.readwrite();
        let mut plant = self.plant.readwrite();
        let mut measurement = self.measurement.as_ref().map(|m| m.readwrite());
        let mut out = BatchOutput {
            observation: obs.as_slice_mut()?,
            reward: reward.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            state: state.as_slice_mut()?,
            t: t.as_slice_mut()?,
            reference: reference.as_slice_mut()?,
            thrust: thrust.as_slice_mut()?,
            reward_terms: terms.as_slice_mut()?,
            quaternion: quaternion.as_slice_mut()?,
            rotor_speed: rotor_speed.as_slice_mut()?,
            plant: plant.as_slice_mut()?,
            measurement: match measurement.as_mut() {
                Some(m) => m.as_slice_mut()?,
                None => &mut [],
            },
        };
        py.detach(|| f(&mut out)).map_err(to_py_err)
    }

    fn into_tuple(self, py: Python<'py>, with_step: bool) -> PyResult<Bound<'py, PyTuple>> {
        let mut items = vec![self.obs.into_any()];
        if with_step {
            items.extend([
                self.reward.into_any(),
                self.terminated.into_any(),
                self.truncated.into_any(),
            ]);
        }
        items.extend([
            self.state.into_any(),
            self.t.into_any(),
            self.reference.into_any(),
            self.thrust.into_any(),
        ]);
        if with_step {
            items.push(self.terms.into_any());
        }
        items.extend([
            self.quaternion.into_any(),
            self.rotor_speed.into_any(),
            self.plant.into_any(),
        ]);
        items.push(match self.measurement {
            Some(m) => m.into_any(),
            None => py.None().into_bound(py),
        });
        PyTuple::new(py, items)
    }
}

impl NativeBatchEnv {
    /// Keeps handles on the arrays a whole-batch call returns, dropping the oldest kept set
    /// beyond [`SPARE_SETS`].
    fn keep(&mut self, arrays: &Arrays<'_>) {
        self.spare.push(arrays.kept());
        if self.spare.len() > SPARE_SETS {
            self.spare.remove(0);
        }
    }
}

#[pymethods]
impl NativeBatchEnv {
    #[new]
    #[pyo3(signature = (task, num_envs, seed=0, num_chunks=0, **kwargs))]
    fn new(
        task: &str,
        num_envs: usize,
        seed: u64,
        num_chunks: usize,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let config = config_for(task, kwargs)?;
        Ok(Self {
            inner: BatchEnv::new(&config, num_envs, num_chunks, seed).map_err(to_py_err)?,
            spare: Vec::with_capacity(SPARE_SETS + 1),
        })
    }

    /// Resets every environment; returns (obs, state, t, reference, thrust, quaternion,
    /// rotor_speed, plant, measurement); measurement is None without sensor noise. `plant` fixes plant values for every environment's episode.
    #[pyo3(signature = (seeds, initial_states=None, plant=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
        initial_states: Option<PyReadonlyArray2<'py, f64>>,
        plant: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let fixed = super::overrides_from_dict(plant)?;
        let n = self.inner.num_envs();
        let starts = match initial_states {
            None => vec![None; n],
            Some(a) => {
                if a.shape() != [n, 12] {
                    return Err(PyValueError::new_err(format!(
                        "initial_state must have shape ({n}, 12), got {:?}",
                        a.shape()
                    )));
                }
                let a = a.as_array();
                a.rows()
                    .into_iter()
                    .map(|row| {
                        let row: Vec<f64> = row.iter().copied().collect();
                        state_from_slice(&row).map(Some).map_err(to_py_err)
                    })
                    .collect::<PyResult<Vec<_>>>()?
            }
        };
        let arrays = Arrays::take(py, &mut self.spare, n, self.inner.has_measurement());
        let inner = &mut self.inner;
        arrays.fill(py, |out| {
            inner.reset_with_plant(&seeds, &starts, &fixed, out)
        })?;
        self.keep(&arrays);
        arrays.into_tuple(py, false)
    }

    /// Resets only the environments `envs` (each at most once; `seeds[k]` reseeds
    /// `envs[k]`, None continues its streams); returns their rows, in that order, laid out
    /// as `reset` returns all of them.
    #[pyo3(signature = (envs, seeds=None))]
    fn reset_envs<'py>(
        &mut self,
        py: Python<'py>,
        envs: Vec<usize>,
        seeds: Option<Vec<Option<u64>>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let seeds = seeds.unwrap_or_else(|| vec![None; envs.len()]);
        let arrays = Arrays::new(py, envs.len(), self.inner.has_measurement());
        let inner = &mut self.inner;
        arrays.fill(py, |out| inner.reset_envs(&envs, &seeds, out))?;
        arrays.into_tuple(py, false)
    }

    /// Steps every environment; returns (obs, reward, terminated, truncated, state, t,
    /// reference, thrust, reward_terms, quaternion, rotor_speed, plant, measurement);
    /// measurement is None without sensor noise.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.inner.num_envs();
        if actions.shape() != [n, 4] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, 4), got {:?}",
                actions.shape()
            )));
        }
        let owned;
        let slice = match actions.as_slice() {
            Ok(s) => s,
            Err(_) => {
                owned = actions.as_array().iter().copied().collect::<Vec<f32>>();
                &owned[..]
            }
        };
        let arrays = Arrays::take(py, &mut self.spare, n, self.inner.has_measurement());
        let inner = &mut self.inner;
        arrays.fill(py, |out| inner.step(slice, out))?;
        self.keep(&arrays);
        arrays.into_tuple(py, true)
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// Number of rapier worlds the environments are split into.
    #[getter]
    fn num_chunks(&self) -> usize {
        self.inner.num_chunks()
    }

    /// Records the environments `envs` (batch indices) to the `.rrd` file `rrd` or the
    /// rerun viewer at `address` (exactly one); recording starts at the next reset or
    /// autoreset. Closes any previous recording. `manifest=False` leaves rerun's chunk
    /// index out of the file, so that memory stays flat over very long recordings.
    #[pyo3(signature = (envs, rrd=None, address=None, manifest=true))]
    fn record(
        &mut self,
        py: Python<'_>,
        envs: Vec<usize>,
        rrd: Option<std::path::PathBuf>,
        address: Option<String>,
        manifest: bool,
    ) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.record(&envs, rrd.as_deref(), address.as_deref(), manifest))
            .map_err(to_py_err)
    }

    /// Batch indices of the recorded environments.
    #[getter]
    fn recorded_envs(&self) -> Vec<usize> {
        self.inner.recorded_envs()
    }

    /// Ends the recorded episodes and completes the recording; raises `OSError` if
    /// recording failed at any point.
    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.close_recording()).map_err(to_py_err)
    }
}
