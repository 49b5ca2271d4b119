//! A small software renderer for `render_mode="rgb_array"`: an orthographic 3-D view of the
//! quadrotor (arms, rotors, thrust), its reference path, its flown trail and the ground
//! grid, drawn into an RGB image. No GPU, no dependencies.
//!
//! The camera looks at `centre` (NED, m) from `azimuth` (rad, clockwise from north, seen
//! from above) and `elevation` (rad above the horizon); `scale` is pixels per metre.

use std::collections::VecDeque;

use nalgebra::Vector3;

use crate::model::state::{body_to_world, idx, position, State};
use crate::model::{QuadParams, Thrust};

/// Image size and camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Image width, px.
    pub width: usize,
    /// Image height, px.
    pub height: usize,
    /// Point looked at, NED, m.
    pub centre: Vector3<f64>,
    /// Azimuth of the viewing direction, rad.
    pub azimuth: f64,
    /// Elevation of the viewing direction, rad.
    pub elevation: f64,
    /// Pixels per metre.
    pub scale: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            width: 480,
            height: 360,
            centre: Vector3::new(0.0, 0.0, -1.5),
            azimuth: 0.6,
            elevation: 0.45,
            scale: 55.0,
        }
    }
}

impl Camera {
    /// Pixel coordinates (x right, y down) of a NED point.
    fn project(&self, p: &Vector3<f64>) -> (f64, f64) {
        // NED → east, north, up.
        let d = p - self.centre;
        let (e, n, u) = (d.y, d.x, -d.z);
        let (sa, ca) = self.azimuth.sin_cos();
        let (se, ce) = self.elevation.sin_cos();
        let right = e * ca - n * sa;
        let depth_up = e * sa + n * ca;
        let up = u * ce - depth_up * se;
        (
            self.width as f64 / 2.0 + self.scale * right,
            self.height as f64 / 2.0 - self.scale * up,
        )
    }
}

/// An RGB8 image, row-major, `height × width × 3`.
pub struct Image {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// Pixel bytes.
    pub data: Vec<u8>,
}

impl Image {
    fn new(width: usize, height: usize, background: [u8; 3]) -> Self {
        let mut data = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            data.extend_from_slice(&background);
        }
        Self {
            width,
            height,
            data,
        }
    }

    fn dot(&mut self, x: i64, y: i64, radius: i64, colour: [u8; 3]) {
        for yy in y - radius..=y + radius {
            for xx in x - radius..=x + radius {
                if xx >= 0 && yy >= 0 && (xx as usize) < self.width && (yy as usize) < self.height {
                    let k = (yy as usize * self.width + xx as usize) * 3;
                    self.data[k..k + 3].copy_from_slice(&colour);
                }
            }
        }
    }

    fn line(&mut self, a: (f64, f64), b: (f64, f64), radius: i64, colour: [u8; 3]) {
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            return;
        }
        let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).clamp(1, 4096);
        for k in 0..=steps {
            let s = k as f64 / steps as f64;
            let x = a.0 + (b.0 - a.0) * s;
            let y = a.1 + (b.1 - a.1) * s;
            self.dot(x.round() as i64, y.round() as i64, radius, colour);
        }
    }
}

/// Keeps what a frame needs across steps: the reference path and the flown trail.
pub struct Renderer {
    camera: Camera,
    params: QuadParams,
    path: Vec<Vector3<f64>>,
    trail: VecDeque<Vector3<f64>>,
    state: State,
    thrust: Thrust,
}

/// Longest trail kept, in control steps.
const TRAIL: usize = 2000;

impl Renderer {
    /// A renderer for a quadrotor with `params`.
    pub fn new(params: &QuadParams, camera: Camera) -> Self {
        Self {
            camera,
            params: params.clone(),
            path: Vec::new(),
            trail: VecDeque::new(),
            state: State::zeros(),
            thrust: Thrust::zeros(),
        }
    }

    /// Starts an episode with its reference path (NED, m).
    pub fn begin(&mut self, path: Vec<Vector3<f64>>, state: &State) {
        self.path = path;
        self.trail.clear();
        self.push(state, &Thrust::zeros());
    }

    /// Adds the state after a step and the thrust applied in it.
    pub fn push(&mut self, state: &State, thrust: &Thrust) {
        if self.trail.len() == TRAIL {
            self.trail.pop_front();
        }
        self.trail.push_back(position(state));
        self.state = *state;
        self.thrust = *thrust;
    }

    /// Draws the current frame.
    pub fn frame(&self) -> Image {
        let cam = &self.camera;
        let mut img = Image::new(cam.width, cam.height, [250, 250, 248]);
        for k in -4..=4 {
            let k = f64::from(k);
            let grey = [215, 215, 215];
            img.line(
                cam.project(&Vector3::new(k, -4.0, 0.0)),
                cam.project(&Vector3::new(k, 4.0, 0.0)),
                0,
                grey,
            );
            img.line(
                cam.project(&Vector3::new(-4.0, k, 0.0)),
                cam.project(&Vector3::new(4.0, k, 0.0)),
                0,
                grey,
            );
        }
        for w in self.path.windows(2) {
            img.line(cam.project(&w[0]), cam.project(&w[1]), 0, [120, 120, 120]);
        }
        let trail: Vec<_> = self.trail.iter().collect();
        for w in trail.windows(2) {
            img.line(cam.project(w[0]), cam.project(w[1]), 0, [31, 119, 180]);
        }
        let s = &self.state;
        let r = body_to_world(s[idx::PHI], s[idx::THETA], s[idx::PSI]);
        let centre = position(s);
        let down = r * Vector3::z();
        for (i, arm) in self.params.rotor_positions().iter().enumerate() {
            let rotor = centre + r * Vector3::from(*arm);
            img.line(cam.project(&centre), cam.project(&rotor), 1, [30, 30, 30]);
            let tip = rotor - down * (0.15 * self.thrust[i]);
            img.line(cam.project(&rotor), cam.project(&tip), 0, [255, 127, 14]);
            let colour = if i == 0 { [214, 39, 40] } else { [60, 60, 60] };
            let (x, y) = cam.project(&rotor);
            img.dot(x.round() as i64, y.round() as i64, 3, colour);
        }
        img
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::state::hover_state;

    #[test]
    fn the_centre_projects_to_the_image_centre_and_up_is_up() {
        let cam = Camera::default();
        let (x, y) = cam.project(&cam.centre);
        assert!((x - 240.0).abs() < 1e-9 && (y - 180.0).abs() < 1e-9);
        let (_, y_up) = cam.project(&(cam.centre + Vector3::new(0.0, 0.0, -1.0)));
        assert!(y_up < y, "a higher point (smaller z) is drawn higher");
    }

    #[test]
    fn a_frame_draws_the_quadrotor_where_it_is() {
        let params = QuadParams::default();
        let mut renderer = Renderer::new(&params, Camera::default());
        let s = hover_state(Vector3::new(0.0, 0.0, -1.5));
        renderer.begin(vec![], &s);
        let img = renderer.frame();
        assert_eq!(img.data.len(), 480 * 360 * 3);
        // The front rotor is red; find a red pixel near its projection.
        let front = Camera::default().project(&Vector3::new(params.arm, 0.0, -1.5));
        let (x, y) = (front.0.round() as usize, front.1.round() as usize);
        let k = (y * 480 + x) * 3;
        assert_eq!(&img.data[k..k + 3], &[214, 39, 40]);
    }
}
