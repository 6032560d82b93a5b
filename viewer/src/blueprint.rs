//! The recording's layout (rerun blueprint): the train followed by the camera, the
//! field from above and the status text, beside a grid of every plot panel.

use super::scene::{Corner, Scene, Tab};
use anyhow::Context;
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes as bpa;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::external::uuid::Uuid;
use rerun::RecordingStream;

/// What a recording stream feeds, which decides how its time panel starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Feed {
    /// A file: the viewer's default (it plays from the start).
    File,
    /// A live viewer: the time cursor follows the newest row.
    Live,
}

/// Soil, the background of the 3D views, and the following view's grid on it.
const SOIL: [u8; 3] = [118, 92, 62];
const SOIL_GRID: [u8; 3] = [92, 70, 46];
/// Columns of each tab's grid of plot panels: two, so that a tab of up to six panels
/// leaves each the height for at least four y ticks.
const PLOT_COLUMNS: u32 = 2;

/// The layout, built by hand so that the 3D view can follow the tractor (the high-level
/// blueprint API cannot set a view's eye). Sent after the first row, so that the
/// timeline it names exists when the viewer reads it.
pub(super) fn send_blueprint(
    rec: &RecordingStream,
    scene: &Scene,
    feed: Feed,
) -> anyhow::Result<()> {
    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .context("recording disabled")?;
    let (bp, storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);
    let layout = Layout { bp };
    let left = [
        layout.following(scene)?,
        layout.field(scene)?,
        layout.view("TextDocument", "Status", "/status", &["+ /status".into()])?,
    ];
    let mut plots = layout.plots(scene)?;
    let paper = layout.view(
        "TextDocument",
        "Against the paper",
        "/paper",
        &["+ /paper".into()],
    )?;
    plots.push((Tab::Paper, paper));
    layout.viewport(&left, &plots)?;
    layout.panels(feed)?;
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

/// The blueprint stream being written: each method logs one part of the layout.
struct Layout {
    bp: RecordingStream,
}

impl Layout {
    /// A view of `class` named `name` over `contents` (query expressions); its path.
    fn view(
        &self,
        class: &str,
        name: &str,
        origin: &str,
        contents: &[String],
    ) -> anyhow::Result<String> {
        let path = format!("/view/{}", Uuid::new_v4());
        let queries = contents
            .iter()
            .map(|q| bpc::QueryExpression(q.as_str().into()));
        self.bp.log(
            format!("{path}/ViewContents"),
            &bpa::ViewContents::new(queries),
        )?;
        self.bp.log(
            path.as_str(),
            &bpa::ViewBlueprint::new(bpc::ViewClass(class.into()))
                .with_display_name(name)
                .with_space_origin(origin),
        )?;
        Ok(path)
    }

    /// Soil as the background of the 3D view at `path`, with or without its grid.
    fn soil(&self, path: &str, grid: bool) -> anyhow::Result<()> {
        self.bp.log(
            format!("{path}/Background"),
            &bpa::Background::new(bpc::BackgroundKind::SolidColor).with_color(SOIL),
        )?;
        self.bp.log(
            format!("{path}/LineGrid3D"),
            &bpa::LineGrid3D::new()
                .with_visible(grid)
                .with_color(SOIL_GRID),
        )?;
        Ok(())
    }

    /// The chase camera: a 3D view in the frame of `/world/chase`, which moves with the
    /// leader's CM and turns with its heading (not its roll or pitch), the eye fixed in
    /// it to the right of the train, ahead of its middle and above it. rerun draws the
    /// entities outside the view's origin (the ground, the train) through the inverse of
    /// the origin's transform, so the camera turns with the tractor in a turn.
    /// `EyeControls3D`'s tracking entity would follow the position only, its direction
    /// fixed in the world. The viewer's own grid is drawn in the view's frame and would
    /// travel with the train, so it is off and the ground's grid lines are shown.
    fn following(&self, scene: &Scene) -> anyhow::Result<String> {
        let follow = self.view(
            "3D",
            &format!("Train (chase camera on the {})", scene.units[0].name),
            "/world/chase",
            &[
                "+ /world/train/**".into(),
                "+ /world/forces/**".into(),
                "+ /world/recent/**".into(),
                "+ /world/ground".into(),
                "+ /world/ground_lines".into(),
            ],
        )?;
        let l = scene.length;
        let target = [-0.5 * l, 0.0, 0.0];
        let eye = [target[0] + 0.25 * l, -0.95 * l, 0.5 * l];
        self.bp.log(
            format!("{follow}/EyeControls3D"),
            &bpa::EyeControls3D::new()
                .with_kind(bpc::Eye3DKind::Orbital)
                .with_position(eye.map(|v| v as f32))
                .with_look_target(target.map(|v| v as f32))
                .with_eye_up([0.0, 0.0, 1.0]),
        )?;
        self.soil(&follow, false)?;
        Ok(follow)
    }

    /// The field from high above, framing every path the run can drive: the middle of
    /// the straight path, seen steeply from its right so that it runs across the view.
    fn field(&self, scene: &Scene) -> anyhow::Result<String> {
        let mut contents = vec![
            "+ /world/**".to_string(),
            "- /world/forces/**".into(),
            "- /world/recent/**".into(),
        ];
        for u in &scene.units {
            // Names at this height would only overlap.
            for leaf in ["label", "tool_label", "front/hinge"] {
                contents.push(format!("- /{}/{leaf}", u.path));
            }
        }
        let field = self.view("3D", "Field (from above)", "/world", &contents)?;
        let [x, y, h] = scene.start;
        let (f, l) = ([h.cos(), h.sin()], [-h.sin(), h.cos()]);
        // Heights from the ground under the middle of the path (0 on flat ground).
        let at = |a: f64, b: f64, z: f64| {
            let (px, py) = (x + a * f[0] + b * l[0], y + a * f[1] + b * l[1]);
            let (mx, my) = (x + 0.5 * scene.reach * f[0], y + 0.5 * scene.reach * f[1]);
            [px as f32, py as f32, (scene.height(mx, my) + z) as f32]
        };
        let half = 0.5 * scene.reach + 15.0;
        let (distance, elevation) = (1.5 * half, 80f64.to_radians());
        let (ahead, back, up) = (
            0.5 * scene.reach,
            distance * elevation.cos(),
            distance * elevation.sin(),
        );
        self.bp.log(
            format!("{field}/EyeControls3D"),
            &bpa::EyeControls3D::new()
                .with_kind(bpc::Eye3DKind::Orbital)
                .with_position(at(ahead, -back, up))
                .with_look_target(at(ahead, 0.0, 0.0))
                .with_eye_up([0.0, 0.0, 1.0]),
        )?;
        self.soil(&field, false)?;
        Ok(field)
    }

    /// A time-series view for every plot panel, each with its legend or none, and its tab.
    fn plots(&self, scene: &Scene) -> anyhow::Result<Vec<(Tab, String)>> {
        let mut plots = Vec::new();
        for p in &scene.panels {
            let path = self.view("TimeSeries", &p.title, &p.origin, &["+ $origin/**".into()])?;
            let legend = match p.legend {
                Some(corner) => {
                    bpa::PlotLegend::new()
                        .with_visible(true)
                        .with_corner(match corner {
                            Corner::LeftTop => bpc::Corner2D::LeftTop,
                            Corner::RightTop => bpc::Corner2D::RightTop,
                        })
                }
                None => bpa::PlotLegend::new().with_visible(false),
            };
            self.bp.log(format!("{path}/PlotLegend"), &legend)?;
            plots.push((p.tab, path));
        }
        Ok(plots)
    }

    /// The viewport: the views of `left` stacked beside tabs of the `plots`, a grid each,
    /// the first tab (the paper's figures) shown.
    fn viewport(&self, left: &[String; 3], plots: &[(Tab, String)]) -> anyhow::Result<()> {
        let container = |kind: bpc::ContainerKind, items: &[String]| {
            let path = format!("/container/{}", Uuid::new_v4());
            let included = items
                .iter()
                .map(|p| bpc::IncludedContent(p.as_str().into()));
            (
                path,
                bpa::ContainerBlueprint::new(kind).with_contents(included),
            )
        };
        let (stack, stack_arch) = container(bpc::ContainerKind::Vertical, left);
        self.bp.log(
            stack.as_str(),
            &stack_arch.with_row_shares([5.0f32, 4.0, 2.0]),
        )?;
        let mut tabs: Vec<Tab> = plots.iter().map(|(t, _)| *t).collect();
        tabs.sort();
        tabs.dedup();
        let mut grids = Vec::new();
        for tab in tabs {
            let views: Vec<String> = (plots.iter())
                .filter(|(t, _)| *t == tab)
                .map(|(_, p)| p.clone())
                .collect();
            let (grid, arch) = container(bpc::ContainerKind::Grid, &views);
            self.bp.log(
                grid.as_str(),
                &arch
                    .with_grid_columns(PLOT_COLUMNS.min(views.len() as u32))
                    .with_display_name(tab.title()),
            )?;
            grids.push(grid);
        }
        let (tabbed, tabbed_arch) = container(bpc::ContainerKind::Tabs, &grids);
        let mut tabbed_arch = tabbed_arch;
        if let Some(first) = grids.first() {
            tabbed_arch = tabbed_arch.with_active_tab(first.as_str());
        }
        self.bp.log(tabbed.as_str(), &tabbed_arch)?;
        let root_id = Uuid::new_v4();
        let root = format!("/container/{root_id}");
        self.bp.log(
            root.as_str(),
            &bpa::ContainerBlueprint::new(bpc::ContainerKind::Horizontal)
                .with_contents([
                    bpc::IncludedContent(stack.as_str().into()),
                    bpc::IncludedContent(tabbed.as_str().into()),
                ])
                .with_col_shares([2.0f32, 3.0]),
        )?;
        self.bp.log(
            "viewport",
            &bpa::ViewportBlueprint::new()
                .with_root_container(bpc::RootContainer(root_id.into()))
                .with_auto_views(false),
        )?;
        Ok(())
    }

    /// The panels: the blueprint tree and the selection folded (the plots need the
    /// width), the time panel on `sim_time`, following the newest row when live.
    fn panels(&self, feed: Feed) -> anyhow::Result<()> {
        for panel in ["blueprint_panel", "selection_panel"] {
            self.bp.log(
                panel,
                &bpa::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed),
            )?;
        }
        let mut time = bpa::TimePanelBlueprint::new()
            .with_state(bpc::PanelState::Expanded)
            .with_timeline(bpc::TimelineName("sim_time".into()));
        if feed == Feed::Live {
            time = time.with_play_state(bpc::PlayState::Following);
        }
        self.bp.log("time_panel", &time)?;
        Ok(())
    }
}
