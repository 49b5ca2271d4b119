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
/// [`ScenarioName::ALL_THESIS`] in that order. The linear MPC (ch. 3) has no such table:
/// the thesis shows its errors only as plots (Figures 3.2–3.4 against the horizons, 7.1
/// beside the others, of which ch. 7 says only that the MPC, the NMPC and the blend
/// "performed similarly"), so no row here holds it.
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
    fn the_linear_mpc_and_random_have_no_figure() {
        for scenario in ScenarioName::ALL_THESIS {
            assert_eq!(thesis_rms(ControllerName::Mpc, scenario), None);
            for controller in [
                ControllerName::Sdre,
                ControllerName::Nmpc,
                ControllerName::Blended,
            ] {
                assert!(thesis_rms(controller, scenario).is_some());
            }
        }
        for controller in ControllerName::ALL {
            assert_eq!(thesis_rms(controller, ScenarioName::Random), None);
        }
        assert_eq!(
            thesis_rms(ControllerName::Nmpc, ScenarioName::Helix).map(|r| r.average),
            Some(0.3831)
        );
    }
}
