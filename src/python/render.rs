//! `NativeRenderer`: rgb_array frames of a single environment.

use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;

use super::env::NativeEnv;
use super::to_py_err;
use crate::model::state::state_from_slice;
use crate::model::Thrust;
use crate::render::{Camera, Renderer};

/// Draws frames of one environment (see `rotorgym.render`).
#[pyclass(module = "rotorgym._native")]
pub struct NativeRenderer {
    inner: Renderer,
}

#[pymethods]
impl NativeRenderer {
    #[new]
    #[pyo3(signature = (env, width=480, height=360))]
    fn new(env: PyRef<'_, NativeEnv>, width: usize, height: usize) -> PyResult<Self> {
        if !(16..=4096).contains(&width) || !(16..=4096).contains(&height) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "frame size must be within 16..=4096 px, got {width} x {height}"
            )));
        }
        let camera = Camera {
            width,
            height,
            scale: Camera::default().scale * height as f64 / 360.0,
            ..Camera::default()
        };
        Ok(Self {
            inner: Renderer::new(&env.inner.episode().config().params, camera),
        })
    }

    /// Starts an episode from `env`'s current reference and `state`.
    fn begin(
        &mut self,
        env: PyRef<'_, NativeEnv>,
        state: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<()> {
        let state = state_from_slice(&state.as_array().to_vec()).map_err(to_py_err)?;
        let path = crate::env::recording::reference_path(env.inner.episode());
        self.inner.begin(path, &state);
        Ok(())
    }

    /// Adds the state after a step and the thrust (N) applied in it.
    fn push(
        &mut self,
        state: PyReadonlyArray1<'_, f64>,
        thrust: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<()> {
        let s: Vec<f64> = state.as_array().to_vec();
        let f: Vec<f64> = thrust.as_array().to_vec();
        if s.len() != 12 || f.len() != 4 {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "push needs a 12-state and 4 thrusts, got {} and {}",
                s.len(),
                f.len()
            )));
        }
        // Any state is drawable (non-finite segments are skipped).
        let state = crate::model::State::from_column_slice(&s);
        self.inner.push(&state, &Thrust::from_column_slice(&f));
        Ok(())
    }

    /// The current frame, uint8 (height, width, 3).
    fn frame<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let image = self.inner.frame();
        PyArray1::from_vec(py, image.data).reshape([image.height, image.width, 3])
    }
}

/// Adds `NativeRenderer` to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeRenderer>()
}
