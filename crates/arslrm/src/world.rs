//! A scenario made ready to fly: model, controller, scene, τ-map and simulators.

use crate::aero::map::TauMap;
use crate::aero::{NoAero, SceneTau, TauField};
use crate::control::Controller;
use crate::cost::CostModel;
use crate::dynamics::Model;
use crate::params::{controller_steps, AeroConfig, PlannerConfig, SimConfig, UncertaintyConfig};
use crate::scenario::{Scenario, Start};
use crate::scene::Scene;
use crate::sim::{Outcome, SimError, SimState, Simulator, Trace};
use crate::trajectory::ReferenceSource;
use std::sync::atomic::AtomicBool;

/// Everything a flight needs, built once from a scenario and shared by
/// threads. Read-only from outside the crate (the accessors below): its
/// parts are built together and must stay consistent.
#[derive(Clone, Debug)]
pub struct World {
    /// Plant (eq. 3-5).
    pub(crate) model: Model,
    /// Controller (section 2.3).
    pub(crate) controller: Controller,
    /// Obstacles, limits and margin.
    pub(crate) scene: Scene,
    /// τ-map of the scene (the world with aerodynamics).
    pub(crate) tau: TauMap,
    /// Simulator settings.
    pub(crate) sim: SimConfig,
    /// Start pose (hovering level).
    pub(crate) start: Start,
    /// How the flown world may differ from this one (`[uncertainty]`; the
    /// default table for a world built from parts).
    pub(crate) uncertainty: UncertaintyConfig,
    /// The planner's energy model, also used to measure executed flights.
    pub(crate) energy: CostModel,
}

impl World {
    /// The plant (eq. 3-5).
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The controller (section 2.3).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
    /// Obstacles, limits and safety margin.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The τ-map of the scene (what the world with aerodynamics flies in).
    pub fn tau(&self) -> &TauMap {
        &self.tau
    }
    /// Simulator settings (`[sim]`).
    pub fn sim(&self) -> &SimConfig {
        &self.sim
    }
    /// The start pose (hovering level).
    pub fn start(&self) -> &Start {
        &self.start
    }
    /// How the flown world may differ from this one (`[uncertainty]`).
    pub fn uncertainty(&self) -> &UncertaintyConfig {
        &self.uncertainty
    }
}

/// A recorded flight.
#[derive(Clone, Debug)]
pub struct Flight {
    /// Recorded columns.
    pub trace: Trace,
    /// How it ended.
    pub outcome: Outcome,
    /// State at the end.
    pub state: SimState,
}

impl World {
    /// Builds the world of a (validated) scenario.
    pub fn new(scn: &Scenario) -> Result<Self, SimError> {
        Self::of_scenario(scn, true)
    }

    /// Builds the world of `scn` and runs `f` on it while its τ-map is built
    /// beside it (`rayon::join`): for work that reads no τ (MP-ARM's and
    /// MP-ARM-DA's search), which then need not wait for the map. Until the
    /// map is in, `f` sees one that evaluates every lookup exactly (slower,
    /// and equal to the map's τ but for features smaller than a cell); the
    /// world returned has the built map.
    pub fn new_beside<R: Send>(
        scn: &Scenario,
        f: impl FnOnce(&World) -> R + Send,
    ) -> Result<(Self, R), SimError> {
        let mut w = Self::of_scenario(scn, false)?;
        let l = w.scene.limits;
        let exact = w.tau.exact().clone();
        let (map, r) = rayon::join(
            || TauMap::new(exact, l.x, l.z, scn.aero.map_resolution),
            || f(&w),
        );
        w.tau = map;
        Ok((w, r))
    }

    /// The world of `scn`, its τ-map built or left to evaluate exactly.
    fn of_scenario(scn: &Scenario, build_map: bool) -> Result<Self, SimError> {
        let mut w = Self::from_parts(
            Model::new(scn.vehicle),
            Controller::new(&Model::new(scn.vehicle), scn.controller),
            scn.scene.clone(),
            &scn.aero,
            scn.sim,
            scn.start,
            &scn.planner,
            build_map,
        )?;
        w.uncertainty = scn.uncertainty;
        Ok(w)
    }

    /// Builds a world from its parts (the τ-map covers the operational
    /// limits); without `build_map`, its map evaluates every lookup exactly.
    #[allow(clippy::too_many_arguments)] // the parts and one switch
    pub(crate) fn from_parts(
        model: Model,
        controller: Controller,
        scene: Scene,
        aero: &AeroConfig,
        sim: SimConfig,
        start: Start,
        planner: &PlannerConfig,
        build_map: bool,
    ) -> Result<Self, SimError> {
        let ctrl_every = controller_steps(&controller.cfg, &sim)?;
        let energy = CostModel::new(&model, planner, sim.dt, ctrl_every);
        let exact = SceneTau::new(&scene, aero, model.params.r);
        let l = scene.limits;
        let tau = if build_map {
            TauMap::new(exact, l.x, l.z, aero.map_resolution)
        } else {
            TauMap::exact_only(exact)
        };
        let w = Self {
            model,
            controller,
            scene,
            tau,
            sim,
            start,
            uncertainty: UncertaintyConfig::default(),
            energy,
        };
        // Validate the simulator assembly (controller period vs dt) once here.
        w.simulator(&NoAero)?;
        Ok(w)
    }

    /// A simulator of this world with the given τ field.
    pub fn simulator<'a, T: TauField>(&'a self, tau: &'a T) -> Result<Simulator<'a, T>, SimError> {
        self.simulator_in(&self.scene, tau)
    }

    /// A simulator of this world's vehicle and controller, monitored against
    /// `scene` instead of the world's (e.g. [`Scene::tightened`]).
    pub fn simulator_in<'a, T: TauField>(
        &'a self,
        scene: &'a Scene,
        tau: &'a T,
    ) -> Result<Simulator<'a, T>, SimError> {
        Simulator::new(&self.model, &self.controller, scene, tau, self.sim)
    }

    /// The steady hover at the start configuration.
    pub fn start_state(&self) -> SimState {
        self.hover_state(&self.start)
    }

    /// The steady hover at `start`, at step 0.
    pub fn hover_state(&self, start: &Start) -> SimState {
        SimState::hover(&self.controller, start.q1, start.q3, start.q7)
    }

    /// Flies `reference` from the start until step `k_end`, recording every
    /// step; `aero` selects the world with or without aerodynamic effects.
    pub fn fly<R: ReferenceSource>(
        &self,
        reference: &R,
        k_end: u64,
        aero: bool,
        cancel: Option<&AtomicBool>,
    ) -> Result<Flight, SimError> {
        self.fly_from(&self.start, reference, k_end, aero, cancel)
    }

    /// [`World::fly`] from another start pose (same scene and vehicle).
    pub fn fly_from<R: ReferenceSource>(
        &self,
        start: &Start,
        reference: &R,
        k_end: u64,
        aero: bool,
        cancel: Option<&AtomicBool>,
    ) -> Result<Flight, SimError> {
        let mut state = self.hover_state(start);
        let mut trace = Trace::with_capacity(k_end.min(1 << 18) as usize + 1);
        let outcome = if aero {
            self.simulator(&self.tau)?
                .run(&mut state, reference, k_end, Some(&mut trace), cancel)
        } else {
            self.simulator(&NoAero)?
                .run(&mut state, reference, k_end, Some(&mut trace), cancel)
        };
        Ok(Flight {
            trace,
            outcome,
            state,
        })
    }
}

impl CostModel {
    /// The cost model of `world`'s vehicle and timing with `cfg`'s weights:
    /// what the built-in strengths plan with.
    pub fn of_world(
        world: &crate::World,
        cfg: &PlannerConfig,
    ) -> Result<Self, crate::sim::SimError> {
        let ctrl_every = world.simulator(&crate::aero::NoAero)?.ctrl_every();
        Ok(Self::new(&world.model, cfg, world.sim.dt, ctrl_every))
    }
}
