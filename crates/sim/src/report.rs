//! What an exact LTI simulation reports: the recursion asked for and the one that ran,
//! with the modal transformation's diagnostics (kept below the plan, its recursions and
//! [`crate::Histories`], which all carry it).

/// Which recursion [`crate::lsim_with`] and [`crate::LsimPlan`] use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LsimMethod {
    /// The modal recursion where its step is cheaper than the dense one (by the flop count
    /// of both, see [`crate::ModalOptions`]) and its transformation is well conditioned
    /// (`cond(V) <= max_cond`), and where a run's error bound is within `tolerance` of the
    /// recorded peaks; otherwise the dense recursion (a run whose bound is too large is
    /// simulated again densely).
    #[default]
    Auto,
    /// Always the dense recursion.
    Dense,
    /// Always the modal recursion (whatever its conditioning; the report gives its error
    /// bound).
    Modal,
}

/// The recursion a run used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LsimPath {
    /// `xi[k+1] = Phi xi[k] + S_u u[k]`, dense.
    Dense,
    /// `z[k+1] = Lambda z[k] + W S_u u[k]`, Lambda block diagonal.
    Modal,
}

/// Diagnostics of the modal transformation of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalReport {
    /// `||V||_1 ||V^-1||_1`.
    pub cond: f64,
    /// Number of diagonal blocks of Lambda.
    pub blocks: usize,
    /// The largest of them.
    pub largest_block: usize,
    /// `||W Phi V - Lambda||_inf` (W the computed `V^-1`).
    pub residual: f64,
    /// `||W V - I||_inf`.
    pub inverse_residual: f64,
    /// State components that enter the recorded signals (a mode that the outputs see
    /// through one combination of its two coordinates contributes one).
    pub output_states: usize,
    /// Cost of a modal step (multiply-adds of the recursion, weighted as sequential work,
    /// plus those of the input and output products and the divergence scan).
    pub step_cost: usize,
    /// Cost of a dense step, counted the same way.
    pub dense_step_cost: usize,
    /// The run's bound on the modal result's deviation from the exact recursion, relative
    /// to the peak of each recorded signal (the largest over signals); `None` in a plan's
    /// report and for runs that did not take the modal path.
    pub error_bound: Option<f64>,
}

/// Which recursion a run (or a plan) used, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LsimReport {
    /// The method asked for.
    pub requested: LsimMethod,
    /// The recursion that produced the result.
    pub path: LsimPath,
    /// The modal transformation, when one was built.
    pub modal: Option<ModalReport>,
    /// Why `Auto` ran the dense recursion, when it did.
    pub fallback: Option<String>,
}
