//! The thesis's tracking figures, typed once: the per-axis and average RMS position errors
//! of Tables 4.2 (SDRE), 5.2 (NMPC) and 6.2 (blend) on the four thesis scenarios. The
//! command line prints them beside the measured errors and the tests hold the experts to
//! them.

use crate::control::ControllerName;
use crate::scenario::ScenarioName;

/// RMS position errors (m) of one controller on one scenario: x, y, z and their average.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThesisRms {
    /// Per-axis RMS error (x, y, z), m.
    pub axes: [f64; 3],
    /// The thesis's "Average RMS", m.
    pub average: f64,
}

const fn rms(x: f64, y: f64, z: f64, average: f64) -> ThesisRms {
    ThesisRms {
        axes: [x, y, z],
        average,
    }
}

/// The thesis tables: per controller, the figures for the scenarios of
/// [`ScenarioName::ALL_THESIS`] in that order. The linear MPC (ch. 3) has no such table.
pub const THESIS_RMS: [(ControllerName, [ThesisRms; 4]); 3] = [
    (
        ControllerName::Sdre,
        [
            rms(1.8916, 1.8898, 1.4606, 1.7473),
            rms(2.3423, 2.1470, 2.7304, 2.4066),
            rms(0.6418, 0.6441, 0.4972, 0.5944),
            rms(1.5530, 1.3305, 1.1539, 1.3458),
        ],
    ),
    (
        ControllerName::Nmpc,
        [
            rms(1.0632, 0.9317, 0.4905, 0.8285),
            rms(0.3296, 0.5430, 0.2768, 0.3831),
            rms(0.4583, 0.4500, 0.3736, 0.4273),
            rms(1.6234, 0.8325, 0.5090, 0.9883),
        ],
    ),
    (
        ControllerName::Blended,
        [
            rms(0.8677, 0.7090, 0.4798, 0.6855),
            rms(0.3417, 0.5544, 0.2998, 0.3986),
            rms(0.4475, 0.4345, 0.3429, 0.4083),
            rms(1.6785, 1.4725, 0.5334, 1.2281),
        ],
    ),
];

/// The thesis's figures for `controller` on `scenario`; `None` for the linear MPC (no
/// table) and for `random` (not a thesis scenario).
pub fn thesis_rms(controller: ControllerName, scenario: ScenarioName) -> Option<ThesisRms> {
    let k = ScenarioName::ALL_THESIS
        .iter()
        .position(|s| *s == scenario)?;
    THESIS_RMS
        .iter()
        .find(|(c, _)| *c == controller)
        .map(|(_, rows)| rows[k])
}

/// The thesis figures a controller is held to on `scenario`: its own table's, and for the
/// linear MPC, which has none, the SDRE's (the loosest of the three tables on every
/// scenario, as a linear controller on the hover model can claim no better). `None` for a
/// scenario the thesis did not fly.
pub fn thesis_bound(controller: ControllerName, scenario: ScenarioName) -> Option<ThesisRms> {
    let table = match controller {
        ControllerName::Mpc => ControllerName::Sdre,
        other => other,
    };
    thesis_rms(table, scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_are_the_mean_of_the_axes_to_the_printed_digits() {
        for (controller, rows) in THESIS_RMS {
            for (row, scenario) in rows.iter().zip(ScenarioName::ALL_THESIS) {
                let mean = row.axes.iter().sum::<f64>() / 3.0;
                assert!(
                    (mean - row.average).abs() < 1.5e-4,
                    "{controller} on {scenario}: {mean} vs {}",
                    row.average
                );
            }
        }
    }

    #[test]
    fn the_mpc_is_held_to_the_loosest_table_and_random_has_no_figure() {
        for scenario in ScenarioName::ALL_THESIS {
            assert_eq!(thesis_rms(ControllerName::Mpc, scenario), None);
            let bound = thesis_bound(ControllerName::Mpc, scenario).unwrap();
            for (_, rows) in THESIS_RMS {
                let k = ScenarioName::ALL_THESIS.iter().position(|s| *s == scenario).unwrap();
                assert!(bound.average >= rows[k].average);
            }
        }
        for controller in ControllerName::ALL {
            assert_eq!(thesis_bound(controller, ScenarioName::Random), None);
        }
    }
}
