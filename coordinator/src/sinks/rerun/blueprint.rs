//! The recording's layout (rerun blueprint): the train followed by the camera above
//! an overview of the field, beside a grid of every plot panel.

use super::scene::Scene;
use anyhow::Context;
use rerun::RecordingStream;

/// The layout, built by hand so that the 3D view can follow the tractor (the high-level
/// blueprint API cannot set a view's eye): the train followed by the camera above an
/// overview of the field, beside a grid of every plot panel; time on `sim_time`.
pub(super) fn send_blueprint(rec: &RecordingStream, scene: &Scene) -> anyhow::Result<()> {
    use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
    use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
    use rerun::external::re_sdk_types::blueprint::components as bpc;
    use rerun::external::uuid::Uuid;

    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .context("recording disabled")?;
    let (bp, storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);
    let view = |class: &str, name: &str, origin: &str, contents: &[&str]| {
        let path = format!("/view/{}", Uuid::new_v4());
        bp.log(
            format!("{path}/ViewContents"),
            &bpa::ViewContents::new(contents.iter().map(|q| bpc::QueryExpression((*q).into()))),
        )?;
        bp.log(
            path.as_str(),
            &bpa::ViewBlueprint::new(bpc::ViewClass(class.into()))
                .with_display_name(name)
                .with_space_origin(origin),
        )?;
        anyhow::Ok(path)
    };
    let leader = format!("/{}", scene.units[0].path);
    // The following camera keeps a distance set by the view's bounds, so this view holds
    // the train and its forces only (the viewer's own grid shows the ground passing).
    let follow = view(
        "3D",
        &format!("Train (camera follows the {})", scene.units[0].name),
        "/world",
        &["+ /world/train/**", "+ /world/forces/**"],
    )?;
    // The field: from the left of the middle of the longest path, looking down on it.
    let [x, y, h] = scene.start;
    let (f, l) = ([h.cos(), h.sin()], [-h.sin(), h.cos()]);
    let at = |a: f64, b: f64, z: f64| {
        [
            (x + a * f[0] + b * l[0]) as f32,
            (y + a * f[1] + b * l[1]) as f32,
            z as f32,
        ]
    };
    bp.log(
        format!("{follow}/EyeControls3D"),
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_tracking_entity(leader.as_str()),
    )?;
    let field = view("3D", "Field", "/world", &["$origin/**"])?;
    let r = scene.reach.max(20.0);
    bp.log(
        format!("{field}/EyeControls3D"),
        &bpa::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_position(at(0.3 * r, 0.6 * r, 0.4 * r))
            .with_look_target(at(0.45 * r, 0.0, 0.0))
            .with_eye_up([0.0, 0.0, 1.0]),
    )?;
    let mut plots = Vec::new();
    for p in &scene.panels {
        plots.push(view("TimeSeries", &p.title, &p.origin, &["$origin/**"])?);
    }
    let container = |kind: bpc::ContainerKind, items: &[String]| {
        let path = format!("/container/{}", Uuid::new_v4());
        let arch = bpa::ContainerBlueprint::new(kind).with_contents(
            items
                .iter()
                .map(|p| bpc::IncludedContent(p.as_str().into())),
        );
        (path, arch)
    };
    let (left, left_arch) = container(bpc::ContainerKind::Vertical, &[follow, field]);
    bp.log(left.as_str(), &left_arch.with_row_shares([3.0f32, 2.0]))?;
    let (grid, grid_arch) = container(bpc::ContainerKind::Grid, &plots);
    bp.log(grid.as_str(), &grid_arch.with_grid_columns(3u32))?;
    let root_id = Uuid::new_v4();
    let root = format!("/container/{root_id}");
    bp.log(
        root.as_str(),
        &bpa::ContainerBlueprint::new(bpc::ContainerKind::Horizontal)
            .with_contents([
                bpc::IncludedContent(left.as_str().into()),
                bpc::IncludedContent(grid.as_str().into()),
            ])
            .with_col_shares([2.0f32, 3.0]),
    )?;
    bp.log(
        "viewport",
        &bpa::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(root_id.into()))
            .with_auto_views(false),
    )?;
    bp.log(
        "time_panel",
        &bpa::TimePanelBlueprint::new().with_timeline(bpc::TimelineName("sim_time".into())),
    )?;
    let msgs = storage.take();
    let Some(LogMsg::SetStoreInfo(info)) = msgs.first() else {
        anyhow::bail!("the blueprint stream did not start with its store info");
    };
    let blueprint_id = info.info.store_id.clone();
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
