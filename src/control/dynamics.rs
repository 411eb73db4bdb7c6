//! Simulation models (docs/design.md §3.4). The controller never sees them; the
//! simulator and the falsifier do.
//!
//! - `single_integrator`: `ẋ = G u + w`, `G = diag(g)` with unknown gains
//!   `g_k ∈ [g_min, g_max]` (drawn by the falsifier);
//! - `omni`: the paper's omnidirectional robot, state `(x1, x2, θ)`,
//!   `ẋ = R(θ) (v1, v2, ω) + w`, `R(θ)` the rotation by `θ` about the vertical
//!   axis (`[[cos, −sin, 0], [sin, cos, 0], [0, 0, 1]]`; `sin` and `cos`
//!   by [`super::trig::sin_cos`], the lanes' function, so a run's bits do
//!   not depend on the CPU or on the lanes it shares; this scalar `rhs` is
//!   a sampled run's first stage and the reference kernel's, while the
//!   lanes take a substep's later stages by angle addition,
//!   [`super::trig::Heading::near`]);
//! - `linear`: `ẋ = A x + B u + w` with `B + Bᵀ ≻ 0` (validated by the
//!   scenario loader).

use nalgebra::Matrix3;

use super::{State, MAX_STATE_DIM};
use crate::scenario::Dynamics;

/// A simulation model with its (drawn) parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Plant {
    /// `ẋ_k = g_k u_k + w_k`.
    SingleIntegrator {
        /// Per-axis gains (unused components 0).
        gains: State,
    },
    /// The omni robot: `ẋ = R(θ) u + w`, `θ = x[2]`.
    Omni,
    /// `ẋ = A x + B u + w` (zero-padded to 3×3).
    Linear {
        /// `A`.
        a: Matrix3<f64>,
        /// `B`.
        b: Matrix3<f64>,
    },
}

/// Why a plant could not be built from a scenario's dynamics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct PlantError(pub String);

impl Plant {
    /// The plant of `dynamics` in dimension `dim` (positions), with the
    /// single-integrator gains `gains` (one per axis, ignored by the other
    /// models). Gains outside the declared bounds are rejected.
    pub fn from_dynamics(
        dynamics: &Dynamics,
        dim: usize,
        gains: &[f64],
    ) -> Result<Plant, PlantError> {
        match dynamics {
            Dynamics::SingleIntegrator { gain_min, gain_max } => {
                if dim > MAX_STATE_DIM || gains.len() != dim {
                    return Err(PlantError(format!(
                        "single_integrator in dimension {dim} needs {dim} gains, found {}",
                        gains.len()
                    )));
                }
                let mut g = State::zeros();
                for (k, &gk) in gains.iter().enumerate() {
                    if !(gk >= *gain_min && gk <= *gain_max) {
                        return Err(PlantError(format!(
                            "gain {gk} of axis {k} is outside the declared bounds [{gain_min}, {gain_max}]"
                        )));
                    }
                    g[k] = gk;
                }
                Ok(Plant::SingleIntegrator { gains: g })
            }
            Dynamics::Omni { .. } => {
                if dim != 2 {
                    return Err(PlantError(format!(
                        "the omni robot is planar, found dimension {dim}"
                    )));
                }
                Ok(Plant::Omni)
            }
            Dynamics::Linear { a, b } => {
                if dim > MAX_STATE_DIM || a.len() != dim || b.len() != dim {
                    return Err(PlantError(format!(
                        "linear dynamics need {dim}×{dim} matrices"
                    )));
                }
                let mut am = Matrix3::zeros();
                let mut bm = Matrix3::zeros();
                for i in 0..dim {
                    if a[i].len() != dim || b[i].len() != dim {
                        return Err(PlantError(format!(
                            "linear dynamics need {dim}×{dim} matrices"
                        )));
                    }
                    for j in 0..dim {
                        am[(i, j)] = a[i][j];
                        bm[(i, j)] = b[i][j];
                    }
                }
                Ok(Plant::Linear { a: am, b: bm })
            }
        }
    }

    /// `ẋ = f(x, u, w)`.
    #[inline(always)]
    pub fn rhs(&self, x: &State, u: &State, w: &State) -> State {
        match self {
            Plant::SingleIntegrator { gains } => gains.component_mul(u) + w,
            Plant::Omni => {
                let (s, c) = super::trig::sin_cos(x[2]);
                State::new(
                    c * u[0] - s * u[1] + w[0],
                    s * u[0] + c * u[1] + w[1],
                    u[2] + w[2],
                )
            }
            Plant::Linear { a, b } => a * x + b * u + w,
        }
    }

    /// A bound on how strongly an input component moves the state
    /// (`max_k Σ_j |∂ẋ_k/∂u_j|`), for choosing substeps.
    pub fn input_gain_bound(&self) -> f64 {
        match self {
            Plant::SingleIntegrator { gains } => gains.amax(),
            // |cos θ| + |sin θ| ≤ √2.
            Plant::Omni => std::f64::consts::SQRT_2,
            Plant::Linear { b, .. } => row_sum_norm(b),
        }
    }

    /// A bound on the drift's own stiffness (`‖A‖_∞` for `linear`, 0 otherwise),
    /// plus for the omni robot the factor by which `|u|` couples into `∂ẋ/∂θ`.
    pub fn drift_stiffness(&self, u_max: f64) -> f64 {
        match self {
            Plant::SingleIntegrator { .. } => 0.0,
            Plant::Omni => std::f64::consts::SQRT_2 * u_max,
            Plant::Linear { a, .. } => row_sum_norm(a),
        }
    }

    /// The single-integrator gains (empty for the other models).
    pub fn gains(&self, dim: usize) -> Vec<f64> {
        match self {
            Plant::SingleIntegrator { gains } => (0..dim).map(|k| gains[k]).collect(),
            _ => Vec::new(),
        }
    }
}

fn row_sum_norm(m: &Matrix3<f64>) -> f64 {
    (0..3)
        .map(|i| (0..3).map(|j| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn omni_rotates_the_body_velocity() {
        let p = Plant::Omni;
        let half_pi = std::f64::consts::FRAC_PI_2;
        let d = p.rhs(
            &State::new(0.0, 0.0, half_pi),
            &State::new(1.0, 0.0, 0.5),
            &State::zeros(),
        );
        assert!((d[0]).abs() < 1e-15 && (d[1] - 1.0).abs() < 1e-15 && d[2] == 0.5);
        let w = State::new(0.1, -0.2, 0.3);
        let d0 = p.rhs(&State::zeros(), &State::new(1.0, 2.0, 3.0), &w);
        assert_eq!(d0, State::new(1.1, 1.8, 3.3));
    }

    #[test]
    fn single_integrator_gains_must_lie_in_their_bounds() {
        let dy = Dynamics::SingleIntegrator {
            gain_min: 0.8,
            gain_max: 1.2,
        };
        let p = Plant::from_dynamics(&dy, 2, &[0.8, 1.2]).unwrap();
        assert_eq!(
            p.rhs(&State::zeros(), &State::new(1.0, 1.0, 0.0), &State::zeros()),
            State::new(0.8, 1.2, 0.0)
        );
        assert!(Plant::from_dynamics(&dy, 2, &[0.7, 1.0]).is_err());
        assert!(Plant::from_dynamics(&dy, 2, &[1.0]).is_err());
        assert_eq!(p.gains(2), vec![0.8, 1.2]);
    }

    #[test]
    fn linear_model_is_affine_in_state_and_input() {
        let dy = Dynamics::Linear {
            a: vec![vec![0.0, 1.0], vec![-1.0, 0.0]],
            b: vec![vec![2.0, 0.0], vec![0.0, 1.0]],
        };
        let p = Plant::from_dynamics(&dy, 2, &[]).unwrap();
        let d = p.rhs(
            &State::new(1.0, 2.0, 0.0),
            &State::new(1.0, 1.0, 0.0),
            &State::new(0.5, 0.0, 0.0),
        );
        assert_eq!(d, State::new(2.0 + 2.0 + 0.5, -1.0 + 1.0, 0.0));
        assert_eq!(p.input_gain_bound(), 2.0);
    }
}
