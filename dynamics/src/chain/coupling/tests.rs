//! [`Exchange`] driven in delivery orders other than [`crate::Train`]'s FIFO gives the
//! train's numbers to the bit, and it accepts only the message it expects.

use super::*;
use crate::presets;
use crate::solve::{ErrorSum, Method, Tolerance};
use crate::{Controller, Train};

type Inbox = Vec<Vec<(Side, PassStage, Pass)>>;

/// A message from member `i` towards `side`, posted in the receiver's inbox.
fn post(inbox: &mut Inbox, i: usize, side: Side, stage: PassStage, pass: Pass) {
    match side {
        Side::Behind => inbox[i + 1].push((Side::Ahead, stage, pass)),
        Side::Ahead => inbox[i - 1].push((Side::Behind, stage, pass)),
    }
}

/// The passes of `stages` with members started back to front and, in every round,
/// polled back to front; each takes its expected message from its inbox, newest first.
fn drive(members: &mut [Member], stages: Range<usize>, h: f64) {
    let n = members.len();
    let mut ex: Vec<Exchange> = (0..n)
        .map(|i| Exchange::new(i, n, stages.clone(), h))
        .collect();
    let mut inbox: Inbox = vec![Vec::new(); n];
    for i in (0..n).rev() {
        ex[i]
            .start(&mut members[i], &mut |s, st, p| {
                post(&mut inbox, i, s, st, p)
            })
            .unwrap();
    }
    loop {
        let mut progressed = false;
        for i in (0..n).rev() {
            let Some(want) = ex[i].expects() else {
                continue;
            };
            let Some(k) = inbox[i].iter().rposition(|(s, st, _)| (*s, *st) == want) else {
                continue;
            };
            let (from, stage, pass) = inbox[i].remove(k);
            ex[i]
                .take(&mut members[i], from, stage, pass, &mut |s, st, p| {
                    post(&mut inbox, i, s, st, p)
                })
                .unwrap();
            progressed = true;
        }
        if !progressed {
            break;
        }
    }
    assert!(
        ex.iter().all(|x| x.expects().is_none()),
        "a member is stuck"
    );
    assert!(inbox.iter().all(Vec::is_empty), "a message was not taken");
}

fn bits(y: &[f64]) -> Vec<u64> {
    y.iter().map(|x| x.to_bits()).collect()
}

/// Steps the train and, alongside, copies of its members driven by [`drive`]; the
/// states and samples must agree to the bit.
fn check(extra: usize, method: Method) {
    let mut train: Train = presets::harmonic_train(extra, method);
    let mut members = train.members().to_vec();
    let tol = Tolerance::default();
    let ctl = Controller {
        h_min: 1e-9,
        h_max: 0.05,
    };
    let mut h = 0.01;
    for step in 0..40 {
        let r = train.step(h, &tol, &ctl).unwrap();
        let stages = members[0].step_stages();
        drive(&mut members, stages, h);
        let tab = method.tableau();
        let accept = if tab.e.is_some() {
            let err = ErrorSum::norm(members.iter().map(|m| m.error(&tol)));
            let d = ctl.decide(tab, err, h);
            assert_eq!(d.h_next.to_bits(), r.h_next.to_bits());
            d.accept
        } else {
            true
        };
        assert_eq!(accept, r.accepted);
        for m in &mut members {
            m.commit(accept);
        }
        h = r.h_next;
        if step % 5 == 0 {
            let samples = train.samples().unwrap();
            if members[0].needs_evaluation() {
                drive(&mut members, 0..1, 0.0);
            }
            let ours: Vec<_> = members.iter().map(Member::observe).collect();
            assert_eq!(format!("{samples:?}"), format!("{ours:?}"), "step {step}");
        }
        for (i, m) in members.iter().enumerate() {
            assert_eq!(
                bits(train.state(i)),
                bits(m.state()),
                "unit {i}, step {step}"
            );
            assert_eq!(train.members()[i].time().to_bits(), m.time().to_bits());
        }
    }
}

#[test]
fn three_units_in_another_order_match_the_train() {
    check(0, Method::Rk4);
    check(0, Method::Dopri5);
}

#[test]
fn five_units_in_another_order_match_the_train() {
    check(2, Method::Rk4);
    check(2, Method::Dopri5);
}

#[test]
fn only_the_expected_message_is_taken() {
    let train = presets::harmonic_train(0, Method::Rk4);
    let mut members = train.members().to_vec();
    let stages = members[0].step_stages();
    let mut x = Exchange::new(1, 3, stages.clone(), 0.01);
    assert_eq!(
        x.expects(),
        Some((Side::Ahead, PassStage::Stage(stages.start)))
    );
    let load = HitchLoad {
        f0: Vector3::zeros(),
        k: nalgebra::Matrix3::zeros(),
    };
    let e = x.take(
        &mut members[1],
        Side::Behind,
        PassStage::Stage(stages.start),
        Pass::Backward(load),
        &mut |_, _, _| panic!("nothing is emitted"),
    );
    assert!(e.is_err());
    // A one-unit train does everything in `start`.
    let mut lone = Exchange::new(0, 1, stages, 0.01);
    let mut sent = 0;
    lone.start(&mut members[0], &mut |_, _, _| sent += 1)
        .unwrap();
    assert_eq!((sent, lone.expects()), (0, None));
}
