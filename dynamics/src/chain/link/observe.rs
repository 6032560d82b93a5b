//! What a unit reports at an evaluated state: the columns of its sample, among them, in
//! slip contact, its tyres, its crab angle and a driving unit's traction.

use super::*;

impl<const N: usize> Evaluation<f64, N> {
    /// [`Link::observe`].
    pub(super) fn observe(&self, p: &Parts, y: &[f64]) -> UnitSample {
        let ev = self;
        let m = ev.motion.as_ref().expect("observe follows an evaluation");
        let chassis = p.unit.chassis();
        let l = &p.layout;
        let angles = p.unit.angles(&y[l.q()]);
        let (roll, pitch) = krylov::roll_pitch(&m.rotation);
        let kinetic = 0.5 * ev.v.iter().zip(&ev.p).map(|(v, p)| v.dot(p)).sum::<f64>();
        let potential = match &p.world.gravity {
            None => channels::potential(&p.unit, m, p.forces.g()),
            Some(g) => {
                channels::potential_along(&p.unit, m, &(g * f64::from(u8::from(p.forces.gravity))))
            }
        };
        let spring: f64 = chassis
            .wheels
            .iter()
            .zip(&m.wheels)
            .map(|(w, wm)| w.spring_energy(wm.clearance))
            .sum();
        UnitSample {
            t: ev.t,
            position: m.cm,
            angles,
            roll,
            pitch,
            velocity: m.v_cm,
            velocity_body: m.rotation.transpose() * m.v_cm,
            omega_body: m.omega_body,
            wheels: m
                .wheels
                .iter()
                .zip(&ev.applied.loads)
                .zip(&y[l.spin()])
                .enumerate()
                .map(|(i, ((w, &(load, _)), &angle))| WheelSample {
                    speed: w.rolling,
                    load,
                    angle,
                    tyre: ev.applied.tyres.get(i).map(|k| TyreSample {
                        kappa: k.slip.kappa,
                        alpha: k.slip.alpha,
                        fx: k.force.fx,
                        fy: k.force.fy,
                    }),
                })
                .collect(),
            hitch_force: ev.hitch_force,
            steer: p.unit.steer_input(ev.t),
            drive_force: ev.applied.drive_force,
            kinetic,
            potential,
            spring,
            powers: ev.applied.powers,
            work: Powers::from_slice(&y[l.work()]),
            crab: l.slip.then(|| {
                let v = m.rotation.transpose() * m.v_cm;
                (-v.y).atan2(v.x)
            }),
            traction: self.traction(p),
        }
    }

    /// A driving unit's wheel slip and tractive efficiency in slip contact (else none):
    /// D497's travel reduction, mean over the driven wheels, and their net pull times
    /// their speed over the drive's power (docs/model.md §12).
    fn traction(&self, p: &Parts) -> Option<TractionSample> {
        let ev = self;
        if !p.layout.slip || p.unit.drive().is_none() {
            return None;
        }
        let wheels = p.unit.chassis().wheels.iter().zip(&ev.applied.tyres);
        let (mut slip, mut pull, mut driven) = (0.0, 0.0, 0.0);
        for (w, (wheel, k)) in wheels.enumerate() {
            if !wheel.driven {
                continue;
            }
            let load = ev.applied.loads[w].0;
            // Net pull: the tyre's force less the resistance to rolling (D497's on soil).
            let resist = k
                .soil
                .map_or(wheel.rolling_resistance * load, |t| t.resistance);
            slip += travel_reduction(k.slip.kappa);
            pull += (k.force.fx - resist) * k.forward;
            driven += 1.0;
        }
        let drive = ev.applied.powers[PowerChannel::Drive];
        Some(TractionSample {
            slip: slip / driven,
            efficiency: if drive > 0.0 { pull / drive } else { 0.0 },
        })
    }
}
