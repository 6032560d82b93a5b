//! Integration in time: the Runge–Kutta methods and their step-size control
//! ([`integrator`]), where each part of a unit's state sits ([`layout`]), the schedule of steps and outputs ([`schedule`]), and the state
//! the integration starts from ([`equilibrium`]).

mod equilibrium;
mod integrator;
mod layout;
mod rest;
mod schedule;
mod slip_start;
mod statics;
mod walk;

pub use equilibrium::{start_states, start_states_in, Start, MAX_SPEED};
pub(crate) use integrator::UnitIntegrator;
pub use integrator::{Controller, Decision, Dense, ErrorSum, Method, Tableau, Tolerance};
pub use layout::Layout;
pub use schedule::{
    Coupling, LoadForecast, MemberCoupling, Planner, PlannerState, Progress, Schedule, SubSteps,
    MIN_STEP, MIN_TOLERANCE,
};
pub use walk::{walk, Walker};

#[cfg(test)]
mod tests;
