//! A rapier world holding one or more quadrotor rigid bodies above a fixed ground.
//!
//! Frames: rapier's world frame is the NED world of DESIGN §1 (gravity `+g` along z, ground
//! the plane z = 0 with the air at z < 0). Each quadrotor body is a dynamic rigid body whose
//! local frame is the FRD body frame, with a cuboid collider of the frame size and mass and
//! principal inertia set explicitly from [`QuadParams`]. Quadrotors sharing a world never
//! collide with each other (collision groups); each one collides with the ground only.
//!
//! Rotor forces are applied at the rotor positions along −z_body, the yaw reaction as a body
//! torque. The thrusts are held over a control period (zero-order hold) while the body-frame
//! directions are re-evaluated at every physics substep.

use ::nalgebra::{UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

use super::convert::{
    from_rapier_rotation, from_rapier_vector, to_rapier_rotation, to_rapier_vector,
};
use super::effects::PlantEffects;
use crate::error::{Error, Result};
use crate::model::state::{body_to_world, euler_from_matrix, idx};
use crate::model::{QuadParams, State, Thrust};

const QUAD_GROUP: Group = Group::GROUP_1;
const GROUND_GROUP: Group = Group::GROUP_2;
/// Extra altitude, m, below which a quadrotor's collider is always enabled.
const COLLISION_MARGIN: f64 = 0.25;
/// Half extent of the ground slab along x and y, m (far beyond any flight volume).
const GROUND_HALF_EXTENT: f64 = 1.0e4;

/// Time-stepping of the rapier world.
///
/// rapier integrates with a first-order (semi-implicit Euler) scheme, so its error against
/// the analytic model falls linearly with the step. Each of the `substeps` rapier steps per
/// control period re-evaluates the body-frame rotor force directions; each of rapier's
/// `solver_iterations` inside a step integrates positions again with the forces of that
/// step, at a fraction of the cost of a full step. The README's substep table measures
/// both; the default (2 substeps × 2 solver iterations) keeps every standard manoeuvre
/// within 1 cm and 0.5° of the fine-step RK4 model after 1.5 s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsConfig {
    /// rapier steps per control period (1..=1000).
    pub substeps: usize,
    /// rapier solver iterations (internal substeps) per rapier step (1..=100).
    pub solver_iterations: usize,
    /// Motor lag, drag and wind (all off by default).
    pub effects: PlantEffects,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            substeps: 2,
            solver_iterations: 2,
            effects: PlantEffects::default(),
        }
    }
}

impl PhysicsConfig {
    /// Refuses zero or absurd step counts and invalid effects.
    pub fn validate(&self) -> Result<()> {
        self.effects.validate()?;
        if self.substeps == 0 || self.substeps > 1000 {
            return Err(Error::InvalidParameter(format!(
                "substeps must be in 1..=1000, got {}",
                self.substeps
            )));
        }
        if self.solver_iterations == 0 || self.solver_iterations > 100 {
            return Err(Error::InvalidParameter(format!(
                "solver_iterations must be in 1..=100, got {}",
                self.solver_iterations
            )));
        }
        Ok(())
    }
}

/// Handles of one quadrotor in the world.
#[derive(Clone, Copy, Debug)]
struct QuadHandles {
    body: RigidBodyHandle,
    collider: ColliderHandle,
}

/// A rapier world with `n` quadrotors and the ground.
pub struct QuadWorld {
    world: PhysicsWorld,
    quads: Vec<QuadHandles>,
    ground: ColliderHandle,
    params: QuadParams,
    substeps: usize,
    /// Rotor positions in the body frame, m (rapier vector type: used on the hot path).
    rotor_arms: [Vector; 4],
    /// Radius of the sphere around the centre that contains the collider box, m.
    bounding_radius: f64,
    /// Whether each quadrotor's collider is enabled (see `update_collision_shells`).
    collider_enabled: Vec<bool>,
    effects: PlantEffects,
    /// Thrust each rotor produces now (follows the command through the motor lag), N.
    rotor_thrust: Vec<Thrust>,
    /// Mean rotor thrust over the last control period, N.
    mean_thrust: Vec<Thrust>,
}

impl QuadWorld {
    /// Builds a world with `count` quadrotors, all at hover at the origin until set.
    ///
    /// The number of rapier steps per control period `params.dt` and rapier's internal
    /// solver iterations come from `config`.
    pub fn new(params: &QuadParams, config: &PhysicsConfig, count: usize) -> Result<Self> {
        params.validate()?;
        config.validate()?;
        let substeps = config.substeps;
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, params.gravity),
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = params.dt / substeps as f64;
        world.integration_parameters.num_solver_iterations = config.solver_iterations;
        // Continuous collision detection is for fast thin bodies; a quadrotor at flight speeds
        // moves a few centimetres a substep, far less than its 0.15 m height.
        world.integration_parameters.max_ccd_substeps = 0;
        // Position stabilization only corrects contact penetration; an episode ends at the
        // first ground contact, so flight never needs it. Off, it saves a third of a step.
        world
            .integration_parameters
            .num_internal_stabilization_iterations = 0;

        let ground_body = world.insert_body(RigidBodyBuilder::fixed());
        let ground = world.insert_collider(
            // A slab whose top face is the plane z = 0. Unlike a half-space, its bounding box
            // is finite, so the broad phase pairs a quadrotor with the ground only when it is
            // near it, and the narrow phase skips bodies in flight.
            ColliderBuilder::cuboid(GROUND_HALF_EXTENT, GROUND_HALF_EXTENT, 0.5)
                .translation(Vector::new(0.0, 0.0, 0.5))
                .collision_groups(InteractionGroups::new(
                    GROUND_GROUP,
                    QUAD_GROUP,
                    InteractionTestMode::And,
                )),
            Some(ground_body),
        );
        let [lx, ly, lz] = params.frame;
        let mut quads = Vec::with_capacity(count);
        for _ in 0..count {
            let mass_props = MassProperties::new(
                Vector::ZERO,
                params.mass,
                Vector::new(params.inertia[0], params.inertia[1], params.inertia[2]),
            );
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .additional_mass_properties(mass_props)
                    .can_sleep(false),
            );
            let collider = world.insert_collider(
                ColliderBuilder::cuboid(lx / 2.0, ly / 2.0, lz / 2.0)
                    .density(0.0)
                    .collision_groups(InteractionGroups::new(
                        QUAD_GROUP,
                        GROUND_GROUP,
                        InteractionTestMode::And,
                    )),
                Some(body),
            );
            quads.push(QuadHandles { body, collider });
        }
        let rotor_arms = params
            .rotor_positions()
            .map(|p| to_rapier_vector(&Vector3::from(p)));
        let bounding_radius = 0.5 * (lx * lx + ly * ly + lz * lz).sqrt();
        Ok(Self {
            bounding_radius,
            collider_enabled: vec![true; count],
            effects: config.effects,
            rotor_thrust: vec![Thrust::repeat(params.hover_thrust()); count],
            mean_thrust: vec![Thrust::zeros(); count],
            world,
            quads,
            ground,
            params: params.clone(),
            substeps,
            rotor_arms,
        })
    }

    /// Number of quadrotors in the world.
    pub fn len(&self) -> usize {
        self.quads.len()
    }

    /// Whether the world holds no quadrotor.
    pub fn is_empty(&self) -> bool {
        self.quads.is_empty()
    }

    /// Physics substeps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The parameters the bodies were built with.
    pub fn params(&self) -> &QuadParams {
        &self.params
    }

    /// Mean thrust of each rotor of quadrotor `i` over the last control period, N: the
    /// command itself without motor lag.
    pub fn applied_thrust(&self, i: usize) -> Thrust {
        self.mean_thrust[i]
    }

    /// Places quadrotor `i` exactly at the public state `s` (pose, body velocities, rates)
    /// and clears its forces. With motor lag, the rotors restart at hover thrust.
    pub fn set_state(&mut self, i: usize, s: &State) {
        let r = body_to_world(s[idx::PHI], s[idx::THETA], s[idx::PSI]);
        let q = UnitQuaternion::from_matrix(&r);
        let v_world = r * Vector3::new(s[idx::U], s[idx::V], s[idx::W]);
        let w_world = r * Vector3::new(s[idx::P], s[idx::Q], s[idx::R]);
        let body = &mut self.world.bodies[self.quads[i].body];
        body.set_translation(Vector::new(s[idx::X], s[idx::Y], s[idx::Z]), true);
        body.set_rotation(to_rapier_rotation(&q), true);
        body.set_linvel(to_rapier_vector(&v_world), true);
        body.set_angvel(to_rapier_vector(&w_world), true);
        body.reset_forces(true);
        body.reset_torques(true);
        self.rotor_thrust[i] = Thrust::repeat(self.params.hover_thrust());
    }

    /// The public state of quadrotor `i` read off its rigid body.
    pub fn state(&self, i: usize) -> State {
        let body = &self.world.bodies[self.quads[i].body];
        let q = from_rapier_rotation(body.rotation());
        let r = q.to_rotation_matrix().into_inner();
        let euler = euler_from_matrix(&r);
        let p = from_rapier_vector(body.translation());
        let v_body = r.transpose() * from_rapier_vector(body.linvel());
        let w_body = r.transpose() * from_rapier_vector(body.angvel());
        let mut s = State::zeros();
        s.fixed_rows_mut::<3>(idx::X).copy_from(&p);
        s.fixed_rows_mut::<3>(idx::PHI).copy_from(&euler);
        s.fixed_rows_mut::<3>(idx::U).copy_from(&v_body);
        s.fixed_rows_mut::<3>(idx::P).copy_from(&w_body);
        s
    }

    fn apply_rotor_forces(&mut self, i: usize, command: &Thrust, lag: f64) {
        let thrust = &mut self.rotor_thrust[i];
        if lag == 1.0 {
            *thrust = *command;
            self.mean_thrust[i] = *command;
        } else {
            *thrust += (command - *thrust) * lag;
            self.mean_thrust[i] += *thrust / self.substeps as f64;
        }
        let thrust = *thrust;
        // Hot path: stay in rapier's own vector types (no conversion per rotor).
        let body = &mut self.world.bodies[self.quads[i].body];
        let rotation = *body.rotation();
        let com = body.translation();
        body.reset_forces(false);
        body.reset_torques(false);
        let down = rotation * Vector::Z;
        let mut yaw = 0.0;
        for (k, arm) in self.rotor_arms.iter().enumerate() {
            let point = com + rotation * *arm;
            body.add_force_at_point(down * -thrust[k], point, false);
            yaw += QuadParams::YAW_SIGNS[k] * self.params.yaw_coeff * thrust[k];
        }
        body.add_torque(down * yaw, false);
        if self.effects.drag > 0.0 {
            let air = from_rapier_vector(body.linvel()) - Vector3::from(self.effects.wind);
            body.add_force(to_rapier_vector(&(-self.effects.drag * air)), false);
        }
    }

    /// Advances the world by one control period with rotor thrusts `thrusts[i]` (N) held on
    /// quadrotor `i`. `thrusts.len()` must equal [`Self::len`].
    pub fn step(&mut self, thrusts: &[Thrust]) {
        debug_assert_eq!(thrusts.len(), self.quads.len());
        self.update_collision_shells();
        let lag = self
            .effects
            .lag_fraction(self.params.dt / self.substeps as f64);
        self.mean_thrust.fill(Thrust::zeros());
        for _ in 0..self.substeps {
            for (i, thrust) in thrusts.iter().enumerate() {
                self.apply_rotor_forces(i, thrust, lag);
            }
            self.world.step();
        }
    }

    /// Enables the collider of every quadrotor that could reach the ground within this
    /// control period and disables the others.
    ///
    /// A quadrotor's collider can only touch the ground once its altitude drops below the
    /// box's bounding radius; one that is higher than that plus twice the distance it can
    /// fall in one period cannot make contact in this step, so keeping it out of the broad
    /// phase changes no result and saves most of the collision-detection cost in flight.
    /// Mass and inertia come from the body, not the collider, so the dynamics are the same.
    fn update_collision_shells(&mut self) {
        let dt = self.params.dt;
        for (k, quad) in self.quads.iter().enumerate() {
            let body = &self.world.bodies[quad.body];
            let altitude = -body.translation().z;
            let sink_speed = body.linvel().z.max(0.0);
            let reach = self.bounding_radius + COLLISION_MARGIN + 2.0 * sink_speed * dt;
            let enable = altitude < reach;
            if enable != self.collider_enabled[k] {
                self.world.colliders[quad.collider].set_enabled(enable);
                self.collider_enabled[k] = enable;
            }
        }
    }

    /// Number of quadrotors whose collider currently takes part in collision detection.
    pub fn colliders_enabled(&self) -> usize {
        self.collider_enabled.iter().filter(|e| **e).count()
    }

    /// Number of collider pairs in the world with an active contact.
    pub fn active_contact_pairs(&self) -> usize {
        self.world
            .contact_pairs()
            .filter(|pair| pair.has_any_active_contact())
            .count()
    }

    /// Whether quadrotor `i` touches the ground (an active rapier contact).
    pub fn ground_contact(&self, i: usize) -> bool {
        self.world
            .contact_pair(self.ground, self.quads[i].collider)
            .is_some_and(|pair| pair.has_any_active_contact())
    }
}
