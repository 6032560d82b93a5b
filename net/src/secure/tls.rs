//! A zenoh configuration made secure: TLS links only, mutual authentication against the
//! run's CA with the identity's certificate for listening and connecting, and the
//! run's access control.

use super::{acl, Identity, CA, CERT, KEY};
use zenoh::Config;

/// Make `config` secure with the identity in `dir`; every endpoint must be `tls/`.
/// Returns the identity.
pub fn apply(
    config: &mut Config,
    dir: &std::path::Path,
    listen: &[String],
    connect: &[String],
) -> anyhow::Result<Identity> {
    for e in listen.iter().chain(connect) {
        anyhow::ensure!(
            e.starts_with("tls/"),
            "--secure needs tls/ endpoints, and {e:?} is not one (e.g. {})",
            match e.split_once('/') {
                Some((_, addr)) => format!("tls/{addr}"),
                None => "tls/127.0.0.1:7447".into(),
            }
        );
    }
    let id = Identity::load(dir)?;
    let path = |name: &str| -> anyhow::Result<String> {
        let p = id.file(name);
        let s = p
            .to_str()
            .ok_or_else(|| anyhow::anyhow!("{}: the path is not UTF-8", p.display()))?;
        Ok(serde_json::to_string(s)?)
    };
    let tls = "transport/link/tls";
    let settings = [
        ("root_ca_certificate", path(CA)?),
        ("listen_certificate", path(CERT)?),
        ("listen_private_key", path(KEY)?),
        ("connect_certificate", path(CERT)?),
        ("connect_private_key", path(KEY)?),
        ("enable_mtls", "true".into()),
        // Peers link to one another on whatever address they listen on, which no
        // certificate names: the CA and the access control authenticate instead.
        ("verify_name_on_connect", "false".into()),
    ];
    for (k, v) in settings {
        let key = format!("{tls}/{k}");
        config
            .insert_json5(&key, &v)
            .map_err(|e| anyhow::anyhow!("zenoh config {key} = {v}: {e}"))?;
    }
    let acl = acl::access_control(id.units()).to_string();
    config
        .insert_json5("access_control", &acl)
        .map_err(|e| anyhow::anyhow!("zenoh config access_control: {e}"))?;
    Ok(id)
}
