//! What an episode logs once (static): the axes, the reference path, the airframe and the
//! episode's description.

use ::rerun as rr;

use super::{f32x3, log_err};
use crate::error::Result;
use crate::log::EpisodeMeta;

/// Logs the static entities of an episode.
pub(super) fn log_static_scene(rec: &rr::RecordingStream, meta: &EpisodeMeta) -> Result<()> {
    rec.log_static("world", &rr::ViewCoordinates::FRD())
        .map_err(log_err)?;
    rec.log_static(
        "world/reference/path",
        &rr::LineStrips3D::new([meta.reference_path.iter().map(|v| f32x3(v.as_slice()))])
            .with_colors([rr::Color::from_rgb(120, 120, 120)])
            .with_radii([rr::Radius::new_ui_points(1.0)]),
    )
    .map_err(log_err)?;
    log_airframe(rec, meta)?;
    log_styles(rec)?;
    rec.log_static("info", &rr::TextDocument::from_markdown(info_text(meta)))
        .map_err(log_err)?;
    Ok(())
}

/// The airframe box and the rotors, in the body frame.
fn log_airframe(rec: &rr::RecordingStream, meta: &EpisodeMeta) -> Result<()> {
    let p = meta.params;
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
    Ok(())
}

/// The static styles of the entities logged per step.
fn log_styles(rec: &rr::RecordingStream) -> Result<()> {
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
    Ok(())
}

/// The `info` document: scenario, controller, seed and plant parameters (markdown).
fn info_text(meta: &EpisodeMeta) -> String {
    let p = meta.params;
    format!(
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
    )
}
