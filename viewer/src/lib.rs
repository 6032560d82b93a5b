//! The rerun sink: the train in 3D and the paper's figures as time series, saved to
//! `recording.rrd` and, on request, streamed to a live viewer (docs/viewer.md).
//!
//! `scene` derives what is drawn from the scenario (geometry, the plot panels and the
//! columns they show), `terrain` draws the ground when it is not flat, `painter` logs
//! the scene and each row into one recording
//! stream, `blueprint` sends the layout, and `sink` feeds the file and the viewer on
//! threads of their own. This module says where the recording goes.

mod blueprint;
mod bodies;
mod painter;
mod panels;
mod paper;
mod parts;
pub mod scene;
mod sink;
mod status;
mod terrain;
mod trails;

pub use scene::{HITCH_FORCE_SCALE, TYRE_LOAD_SCALE};
pub use sink::{RerunSink, FRAME_RATE, INDEXED_ROWS};

use std::net::{TcpStream, ToSocketAddrs};
use std::path::PathBuf;
use std::time::Duration;

/// Where the recording goes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum RerunTarget {
    /// No recording at all (`--rerun off`).
    Off,
    /// Only `recording.rrd` in the run folder: the default, without `--rerun`.
    #[default]
    File,
    /// Start a viewer (`rerun` on PATH) and stream to it, besides `recording.rrd`.
    Spawn,
    /// Stream to a viewer listening at this URL, besides `recording.rrd`.
    Connect(String),
    /// Save to this file instead of `recording.rrd`.
    Save(PathBuf),
}

/// The viewer a bare `--rerun connect` streams to.
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";
/// The recording's file name in the run folder.
pub const RECORDING_FILE: &str = "recording.rrd";
/// The rerun application id of every run.
pub const APP_ID: &str = "agritrain";

impl RerunTarget {
    /// The CLI forms `--rerun spawn | connect [URL] | save FILE | off`.
    pub fn parse(mode: &str, arg: Option<&str>) -> anyhow::Result<RerunTarget> {
        match (mode, arg) {
            ("off", None) => Ok(RerunTarget::Off),
            ("spawn", None) => Ok(RerunTarget::Spawn),
            ("connect", url) => {
                let url = url.unwrap_or(DEFAULT_URL);
                viewer_address(url)?;
                Ok(RerunTarget::Connect(url.to_string()))
            }
            ("save", Some(file)) if !file.is_empty() => Ok(RerunTarget::Save(file.into())),
            ("save", _) => anyhow::bail!("--rerun save needs a file, e.g. `--rerun save run.rrd`"),
            ("off" | "spawn", Some(a)) => {
                anyhow::bail!("--rerun {mode} takes no argument, got `{a}`")
            }
            (m, _) => {
                anyhow::bail!("unknown --rerun mode `{m}` (spawn, connect [URL], save FILE or off)")
            }
        }
    }
}

/// Host and port of a viewer URL `rerun+http://HOST:PORT/proxy` (rerun's own parser).
fn viewer_address(url: &str) -> anyhow::Result<(String, u16)> {
    let uri: rerun::external::re_uri::ProxyUri = url.parse().map_err(|e| {
        anyhow::anyhow!("bad viewer URL `{url}`: {e} (expected e.g. {DEFAULT_URL})")
    })?;
    let host = uri.origin.host.to_string();
    let host = host
        .trim_start_matches('[')
        .trim_end_matches(']')
        .to_string();
    Ok((host, uri.origin.port))
}

/// Whether something accepts connections at the viewer's address (checked before a
/// gRPC sink is made: one with nobody listening retries forever).
fn listening(url: &str) -> bool {
    let Ok((host, port)) = viewer_address(url) else {
        return false;
    };
    let Ok(addrs) = (host.as_str(), port).to_socket_addrs() else {
        return false;
    };
    addrs
        .into_iter()
        .any(|a| TcpStream::connect_timeout(&a, Duration::from_millis(300)).is_ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_forms_parse() {
        assert_eq!(RerunTarget::parse("off", None).unwrap(), RerunTarget::Off);
        assert_eq!(
            RerunTarget::parse("spawn", None).unwrap(),
            RerunTarget::Spawn
        );
        assert_eq!(
            RerunTarget::parse("connect", None).unwrap(),
            RerunTarget::Connect(DEFAULT_URL.into())
        );
        let url = "rerun+http://localhost:9000/proxy";
        assert_eq!(
            RerunTarget::parse("connect", Some(url)).unwrap(),
            RerunTarget::Connect(url.into())
        );
        assert_eq!(
            RerunTarget::parse("save", Some("a/b.rrd")).unwrap(),
            RerunTarget::Save("a/b.rrd".into())
        );
        assert_eq!(RerunTarget::default(), RerunTarget::File);
        for (mode, arg) in [
            ("save", None),
            ("spawn", Some("x")),
            ("view", None),
            ("connect", Some("http://127.0.0.1:9876")),
        ] {
            assert!(RerunTarget::parse(mode, arg).is_err(), "{mode} {arg:?}");
        }
        assert_eq!(
            viewer_address("rerun+http://127.0.0.1:4321/proxy").unwrap(),
            ("127.0.0.1".to_string(), 4321)
        );
    }
}
