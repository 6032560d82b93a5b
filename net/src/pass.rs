//! A hitch pass and its message, both ways: the one place where the choreography's
//! [`Pass`] meets the wire's [`Body`] (the values inside convert through [`Wire`]).

use crate::edge::Wire;
use dynamics::{HitchLoad, HitchMotion, Knot, Pass, PassStage, Track};
use nalgebra::Vector3;
use proto::{Body, Evaluation, Phase, Stage};

/// The wire's name of a pass of `evaluation`.
pub fn wire_stage(evaluation: Evaluation, stage: PassStage) -> anyhow::Result<Stage> {
    let phase = match stage {
        PassStage::Stage(s) => Phase::Stage(u8::try_from(s)?),
        PassStage::Final => Phase::Closing,
    };
    Ok(Stage::new(evaluation, phase))
}

/// The message that carries a pass of `evaluation` at `stage`.
pub fn to_body(evaluation: Evaluation, stage: PassStage, pass: Pass) -> anyhow::Result<Body> {
    let stage = wire_stage(evaluation, stage)?;
    Ok(match pass {
        Pass::Forward { accel, motion } => Body::Forward {
            stage,
            accel: accel.map(|a| a.to_wire()),
            motion: motion.map(|m| m.to_wire()),
        },
        Pass::Backward(load) => Body::Backward {
            stage,
            load: load.to_wire(),
        },
        Pass::Track { accel, track } => Body::Track {
            stage,
            accel: accel.map(|a| a.to_wire()),
            knots: track.knots().to_vec().to_wire(),
        },
    })
}

/// The pass a hitch message carries.
pub fn from_body(body: Body) -> anyhow::Result<Pass> {
    Ok(match body {
        Body::Forward { accel, motion, .. } => Pass::Forward {
            accel: accel.map(Vector3::from_wire).transpose()?,
            motion: motion.map(HitchMotion::from_wire).transpose()?,
        },
        Body::Backward { load, .. } => Pass::Backward(HitchLoad::from_wire(load)?),
        Body::Track { accel, knots, .. } => Pass::Track {
            accel: accel.map(Vector3::from_wire).transpose()?,
            track: Track::new(Vec::<Knot>::from_wire(knots)?)?,
        },
        other => anyhow::bail!("expected a hitch pass, got {}", other.kind()),
    })
}
