//! A zenoh configuration made secure: TLS links only, mutual authentication against the
//! run's CA with the identity's certificate for listening and connecting, and the
//! run's access control.

use super::{acl, Identity, CA, CERT, KEY};
use serde_json::Value;
use zenoh::Config;

/// Make `config` secure with the identity in `dir`; every endpoint in it (given on the
/// command line or by a config file) must be `tls/`. Returns the identity.
pub fn apply(config: &mut Config, dir: &std::path::Path) -> anyhow::Result<Identity> {
    only_tls(config)?;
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

/// Refuse any listen or connect endpoint that is not `tls/`.
fn only_tls(config: &Config) -> anyhow::Result<()> {
    fn strings<'a>(v: &'a Value, out: &mut Vec<&'a str>) {
        match v {
            Value::String(s) => out.push(s),
            Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
            Value::Object(o) => o.values().for_each(|x| strings(x, out)),
            _ => {}
        }
    }
    for key in ["listen/endpoints", "connect/endpoints"] {
        let json = config
            .get_json(key)
            .map_err(|e| anyhow::anyhow!("zenoh config {key}: {e}"))?;
        let value: Value = serde_json::from_str(&json)?;
        let mut endpoints = Vec::new();
        strings(&value, &mut endpoints);
        for e in endpoints {
            anyhow::ensure!(
                e.starts_with("tls/"),
                "--secure needs tls/ endpoints, and {e:?} ({key}) is not one (e.g. {})",
                match e.split_once('/') {
                    Some((_, addr)) => format!("tls/{addr}"),
                    None => "tls/127.0.0.1:7447".into(),
                }
            );
        }
    }
    Ok(())
}
