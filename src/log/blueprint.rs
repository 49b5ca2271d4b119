//! The viewer layout sent with the recordings: the default blueprint of the `rotorgym`
//! application, so that a file or a live stream opens on a large 3-D view beside one plot
//! per axis with the flown and reference positions overlaid, then attitude, rotor thrusts,
//! reward and solver time (instead of the viewer's automatic grid of small panels).

use ::rerun as rr;
use rr::blueprint::components::{PanelState, PlayState};
use rr::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, TimePanel, TimeSeriesView, Vertical,
};

/// Name of the 3-D view.
pub const SCENE_VIEW: &str = "flight (NED, m)";

/// The plots beside the 3-D view: (name, entity paths).
pub const PLOTS: [(&str, &[&str]); 7] = [
    (
        "x (m): flown, reference",
        &["/plots/position/x", "/plots/reference/x"],
    ),
    (
        "y (m): flown, reference",
        &["/plots/position/y", "/plots/reference/y"],
    ),
    (
        "z (m, down): flown, reference",
        &["/plots/position/z", "/plots/reference/z"],
    ),
    ("attitude (rad)", &["/plots/euler/**"]),
    ("rotor thrust (N)", &["/plots/thrust/**"]),
    ("reward", &["/plots/reward"]),
    ("solve time (ms)", &["/plots/solve_time_ms"]),
];

/// The layout: the 3-D view on the left (60 % of the width), the plots stacked on the right;
/// the blueprint and selection panels start collapsed so that the views get the room, and
/// the time panel follows the latest data on the `sim_time` timeline (a finished file opens
/// on its last step, with the whole flown path drawn; a live stream stays current).
pub fn layout() -> Blueprint {
    let plots: Vec<ContainerLike> = PLOTS
        .iter()
        .map(|(name, contents)| {
            TimeSeriesView::new(*name)
                .with_origin("/")
                .with_contents(contents.iter().copied())
                .into()
        })
        .collect();
    let scene: ContainerLike = Spatial3DView::new(SCENE_VIEW)
        .with_origin("/world")
        .with_contents(["/world/**"])
        .into();
    let root = Horizontal::new([scene, Vertical::new(plots).into()]).with_column_shares([0.6, 0.4]);
    Blueprint::new(root)
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline("sim_time")
                .with_play_state(PlayState::Following),
        )
}

/// Sends the layout to `rec` as the application's default blueprint (it applies to every
/// recording of the application in the viewer, also those opened later).
pub fn send(rec: &rr::RecordingStream) -> rr::RecordingStreamResult<()> {
    layout().send(
        rec,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_plotted_entity_is_one_the_recorder_logs() {
        let logged: Vec<String> = super::super::rerun::SERIES
            .iter()
            .chain([&super::super::rerun::SOLVE_TIME])
            .map(|p| format!("/{p}"))
            .collect();
        for (name, contents) in PLOTS {
            for query in contents {
                let hit = match query.strip_suffix("/**") {
                    Some(prefix) => logged.iter().any(|p| p.starts_with(&format!("{prefix}/"))),
                    None => logged.iter().any(|p| p == query),
                };
                assert!(hit, "plot {name:?} shows {query}, which is never logged");
            }
        }
        for logged_path in &logged {
            let shown =
                PLOTS
                    .iter()
                    .flat_map(|(_, c)| c.iter())
                    .any(|q| match q.strip_suffix("/**") {
                        Some(prefix) => logged_path.starts_with(&format!("{prefix}/")),
                        None => q == logged_path,
                    });
            assert!(shown, "{logged_path} is logged but in no plot");
        }
    }
}
