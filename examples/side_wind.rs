//! A fifth strength, "MP-ARM-DA + steady side wind", with the public API
//! only: MP-ARM-DA's closed-loop check, each edge flown with a steady wind
//! pushing the vehicle sideways. Plans on the bridge with a small budget,
//! flies the plan in the world (aerodynamics on, no wind), prints the verdict:
//! `cargo run --release -p arslrm --example side_wind`

use arslrm::aero::NoAero;
use arslrm::dynamics::State;
use arslrm::plan::{execute_plan, plan_with, CostModel, LevelPose, MotionValidator, Strength};
use arslrm::sim::{Disturbance, SimState, Simulator};
use arslrm::trajectory::{ReferenceSource, Segment, SegmentRef, SmoothReference};
use arslrm::{Hooks, Scenario, World};

/// A steady wind along +x, as its drag on the vehicle \[N\]: a constant
/// force at the UAV's centre (the vehicle's own speed, a few dm/s, is
/// neglected against the wind's).
struct SideWind(f64);

impl SideWind {
    /// Sea-level air \[kg/m³\]; drag area `C_d A` seen from the side \[m²\].
    const RHO: f64 = 1.225;
    const CD_A: f64 = 0.1;
    /// The drag `½ ρ C_d A v²` of a wind of `v` \[m/s\].
    fn of_speed(v: f64) -> Self {
        Self(0.5 * Self::RHO * Self::CD_A * v * v)
    }
}

impl Disturbance for SideWind {
    fn feedback(&self, _k: u64, x: &State) -> State {
        *x // exact sensing
    }
    fn force(&self, _k: u64, _t: f64, _x: &State) -> [f64; 2] {
        [self.0, 0.0]
    }
}

/// Every edge, goal hover and smooth piece flown in the wind.
struct WindyClosedLoop<'a>(Simulator<'a, NoAero, SideWind>);

impl WindyClosedLoop<'_> {
    fn fly(&self, from: &SimState, r: &impl ReferenceSource, k_end: u64) -> Option<SimState> {
        let mut s = *from;
        let out = self.0.run(&mut s, r, k_end, None, None);
        out.is_completed().then_some(s)
    }
    fn edge(&self, seg: &Segment) -> SegmentRef {
        let dt = self.0.cfg.dt;
        SegmentRef { seg: *seg, dt }
    }
}

impl MotionValidator for WindyClosedLoop<'_> {
    type Data = SimState;
    const PATH_DEPENDENT: bool = true;
    fn check_edge(&self, parent: &SimState, seg: &Segment) -> Option<SimState> {
        self.fly(parent, &self.edge(seg), seg.k_end())
    }
    fn check_hold(&self, at: &SimState, seg: &Segment, steps: u64) -> Option<SimState> {
        self.fly(at, &self.edge(seg), at.k + steps)
    }
    fn check_span(&self, s: &SimState, r: &SmoothReference, _: u64, k1: u64) -> Option<SimState> {
        self.fly(s, r, k1)
    }
    fn flown_state(data: &SimState) -> Option<SimState> {
        Some(*data)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/bridge.toml");
    let scn = Scenario::load(path)?;
    let world = World::new(&scn)?;
    let mut cfg = scn.planner;
    (cfg.iterations, cfg.max_iterations) = (300, 1500);
    let wind = SideWind::of_speed(3.0);
    println!("steady side wind of 3 m/s: {:.2} N along +x", wind.0);
    let strength = Strength {
        name: "mp-arm-da+side-wind".into(),
        state_validity: &LevelPose::of_world(&world),
        motion_validator: WindyClosedLoop(world.simulator(&NoAero)?.with_disturbance(wind)),
        root: world.start_state(),
        objective: &CostModel::of_world(&world, &cfg)?,
        termination: None,
    };
    let plan = plan_with(&world, scn.goal, &cfg, &strength, &Hooks::default())?;
    let (name, status, n) = (&plan.strength, plan.status, plan.iterations);
    println!(
        "{name}: {status:?} after {n} iterations, {:.1} s",
        plan.time_s
    );
    let Some(exec) = execute_plan(&world, &plan, scn.goal.point, None)? else {
        return Ok(());
    };
    let (cost, hit, clear) = (plan.cost, exec.collided, exec.min_clearance);
    println!("cost {cost:.2} · collided {hit} · min clearance {clear:.3} m");
    println!("executed {}: {}", exec.world_name(), exec.verdict());
    Ok(())
}
