//! Where a unit's wheels and tool point meet the ground, found once per evaluation at
//! the state's real part (docs/model.md §11).

use super::*;

/// Every wheel's contact with the ground, then the tool point's, into `out`; a point the
/// ground does not cover stops the run, naming it.
pub(super) fn find_contacts<T: Scalar>(
    unit: &UnitModel,
    ground: &ground::Ground,
    motion: &Motion<T>,
    t: f64,
    out: &mut Vec<Contact>,
) -> Result<(), DynamicsError> {
    let at = |what: String, p: &Vector3<f64>| {
        ground::contact(ground, p).map_err(|e| DynamicsError::OffGround {
            t,
            what,
            x: p.x,
            y: p.y,
            z: p.z,
            reason: e.to_string(),
        })
    };
    for (w, wm) in unit.chassis().wheels.iter().zip(&motion.wheels) {
        out.push(at(format!("wheel {}", w.name), &wm.centre.map(|x| x.re()))?);
    }
    if let Some(tool) = &motion.tool {
        out.push(at("the tool line".into(), &tool.position.map(|x| x.re()))?);
    }
    Ok(())
}
