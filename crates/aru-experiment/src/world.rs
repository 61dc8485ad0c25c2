//! The scenario environments behind one type: [`World`] dispatches every [`Env`] and
//! [`Scenario`] call to the scenario it holds (a `match`, no virtual call, so the learners'
//! step loop stays monomorphic). Adding a scenario means a module in `aru-uav` implementing
//! [`Scenario`], a [`ScenarioKind`] variant, and one line in the `worlds!` list below.

use crate::error::ExperimentError;
use aru_config::Valid;
use aru_rl::{Env, FiniteMdp, Step};
use aru_uav::cells::KnownModel;
use aru_uav::grid::GridWorld;
use aru_uav::mission::Mission;
use aru_uav::reward::RewardRule;
use aru_uav::scenario::Optimum;
use aru_uav::scenario::Scenario;
use aru_uav::scenario::ScenarioKind;
use aru_uav::scene::{Metric, Scene};
use aru_uav::updown::UpDown;
use rand::Rng;

macro_rules! worlds {
    ($($variant:ident($ty:ty)),+ $(,)?) => {
        /// A scenario environment.
        #[derive(Debug, Clone)]
        pub enum World {
            $(
                #[doc = concat!("`", stringify!($ty), "`.")]
                $variant(Box<$ty>),
            )+
        }

        macro_rules! dispatch {
            ($self:expr, $w:ident => $e:expr) => {
                match $self {
                    $(World::$variant($w) => $e,)+
                }
            };
        }
    };
}

worlds! {
    Grid(GridWorld),
    Updown(UpDown),
    Mission(Mission),
}

impl World {
    /// Builds the scenario `kind` of a checked configuration over `scene`.
    pub fn build(
        valid: &Valid,
        kind: ScenarioKind,
        scene: &Scene,
    ) -> Result<World, ExperimentError> {
        let scenario_error = |source| ExperimentError::Scenario {
            scenario: kind.name(),
            source,
        };
        Ok(match kind {
            ScenarioKind::Grid => World::Grid(Box::new(
                GridWorld::new(scene, &valid.grid_spec()).map_err(scenario_error)?,
            )),
            ScenarioKind::Updown => World::Updown(Box::new(
                UpDown::new(scene, &valid.updown_spec()).map_err(scenario_error)?,
            )),
            ScenarioKind::Mission => World::Mission(Box::new(
                Mission::new(scene, &valid.mission_spec()).map_err(scenario_error)?,
            )),
        })
    }
}

impl Env for World {
    fn num_states(&self) -> usize {
        dispatch!(self, w => w.num_states())
    }
    fn num_actions(&self) -> usize {
        dispatch!(self, w => w.num_actions())
    }
    #[inline]
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> usize {
        dispatch!(self, w => w.reset(rng))
    }
    #[inline]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Step {
        dispatch!(self, w => w.step(action, rng))
    }
    #[inline]
    fn legal_actions(&self, state: usize) -> u64 {
        dispatch!(self, w => w.legal_actions(state))
    }
}

impl Scenario for World {
    fn name(&self) -> &'static str {
        dispatch!(self, w => Scenario::name(&**w))
    }
    fn scene(&self) -> &Scene {
        dispatch!(self, w => Scenario::scene(&**w))
    }
    fn metric(&self) -> Option<Metric> {
        dispatch!(self, w => Scenario::metric(&**w))
    }
    fn metric_name(&self) -> &'static str {
        dispatch!(self, w => Scenario::metric_name(&**w))
    }
    fn metric_unit(&self) -> &'static str {
        dispatch!(self, w => Scenario::metric_unit(&**w))
    }
    fn action_names(&self) -> &'static [&'static str] {
        dispatch!(self, w => Scenario::action_names(&**w))
    }
    fn known_model(&self) -> KnownModel {
        dispatch!(self, w => Scenario::known_model(&**w))
    }
    fn centre_m(&self, state: usize) -> [f64; 3] {
        dispatch!(self, w => Scenario::centre_m(&**w, state))
    }
    fn max_steps(&self) -> usize {
        dispatch!(self, w => Scenario::max_steps(&**w))
    }
    fn start_state(&self) -> usize {
        dispatch!(self, w => Scenario::start_state(&**w))
    }
    fn is_goal(&self, state: usize) -> bool {
        dispatch!(self, w => Scenario::is_goal(&**w, state))
    }
    fn goal_centre_m(&self) -> [f64; 3] {
        dispatch!(self, w => Scenario::goal_centre_m(&**w))
    }
    fn shortest_steps(&self) -> usize {
        dispatch!(self, w => Scenario::shortest_steps(&**w))
    }
    fn expected_metric(&self) -> &[f64] {
        dispatch!(self, w => Scenario::expected_metric(&**w))
    }
    fn expected_reward(&self) -> &[f64] {
        dispatch!(self, w => Scenario::expected_reward(&**w))
    }
    fn position_m(&self) -> [f64; 3] {
        dispatch!(self, w => Scenario::position_m(&**w))
    }
    fn last_metric(&self) -> f64 {
        dispatch!(self, w => Scenario::last_metric(&**w))
    }
    fn cell_edges_m(&self) -> (Vec<f64>, Vec<f64>) {
        dispatch!(self, w => Scenario::cell_edges_m(&**w))
    }
    fn rule(&self) -> Option<RewardRule> {
        dispatch!(self, w => Scenario::rule(&**w))
    }
    fn rule_name(&self) -> &'static str {
        dispatch!(self, w => Scenario::rule_name(&**w))
    }
    fn step_time_s(&self) -> f64 {
        dispatch!(self, w => Scenario::step_time_s(&**w))
    }
    fn plan_cell(&self, state: usize) -> (usize, usize, usize) {
        dispatch!(self, w => Scenario::plan_cell(&**w, state))
    }
    fn plan_shape(&self) -> (usize, usize) {
        dispatch!(self, w => Scenario::plan_shape(&**w))
    }
    fn known_model_is_exact(&self) -> bool {
        dispatch!(self, w => Scenario::known_model_is_exact(&**w))
    }
    fn optimum(&self, known: &FiniteMdp, max_work: u64) -> Optimum {
        dispatch!(self, w => Scenario::optimum(&**w, known, max_work))
    }
    fn policy_return(&self, known: &FiniteMdp, policy: &[usize]) -> f64 {
        dispatch!(self, w => Scenario::policy_return(&**w, known, policy))
    }
    fn baseline(&self) -> Option<(&'static str, f64)> {
        dispatch!(self, w => Scenario::baseline(&**w))
    }
}
