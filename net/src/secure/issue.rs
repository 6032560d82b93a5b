//! Making a run's certificates: a private CA and one identity per participant, each in a
//! folder of its own (`coordinator/`, `unit-0/` …), all sharing one random run token.

use super::files::{self, CA, CERT, KEY, TOKEN, UNITS};
use super::Who;
use anyhow::Context;
use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};
use std::path::{Path, PathBuf};
use time::{Duration, OffsetDateTime};

/// How long the certificates of a run are valid [days].
pub const VALID_DAYS: i64 = 365;

/// The folder of the CA's private key (needed by no participant).
pub const CA_DIR: &str = "ca";

/// What [`issue`] made.
#[derive(Debug)]
pub struct Issued {
    /// The folder of each participant, the coordinator's first.
    pub folders: Vec<(Who, PathBuf)>,
    /// The CA's private key.
    pub ca_key: PathBuf,
}

/// Make a CA and identities for the coordinator and `units` units in `dir`. Existing
/// certificates there are an error unless `force`, which replaces them.
pub fn issue(dir: &Path, units: u32, force: bool) -> anyhow::Result<Issued> {
    anyhow::ensure!(
        (1..=proto::MAX_UNITS).contains(&units),
        "a train has 1 to {} units, not {units}",
        proto::MAX_UNITS
    );
    clear(dir, force)?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;

    let (not_before, not_after) = validity()?;
    let mut ca_params = CertificateParams::new(Vec::<String>::new())?;
    let mut run_id = [0u8; 8];
    getrandom::fill(&mut run_id).map_err(|e| anyhow::anyhow!("no randomness: {e}"))?;
    ca_params.distinguished_name.push(
        DnType::CommonName,
        format!("agritrain run CA {}", hex(&run_id)),
    );
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca_params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    ca_params.not_before = not_before;
    ca_params.not_after = not_after;
    let ca_key = KeyPair::generate_for(&rcgen::PKCS_ECDSA_P256_SHA256)?;
    let ca_pem = ca_params.self_signed(&ca_key)?.pem();
    let ca = Issuer::new(ca_params, ca_key);

    let mut token = [0u8; 32];
    getrandom::fill(&mut token).map_err(|e| anyhow::anyhow!("no randomness: {e}"))?;
    let token = hex(&token);

    let ca_dir = files::create_dir(&dir.join(CA_DIR))?;
    let ca_key_path = ca_dir.join("ca.key");
    files::create(&ca_key_path, ca.key().serialize_pem().as_bytes(), 0o600)?;
    files::create(&ca_dir.join(CA), ca_pem.as_bytes(), 0o644)?;

    let everyone = std::iter::once(Who::Coordinator).chain((0..units).map(Who::Unit));
    let mut folders = Vec::new();
    for who in everyone {
        let mut params =
            CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()])?;
        params
            .distinguished_name
            .push(DnType::CommonName, who.common_name());
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        params.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        params.is_ca = IsCa::ExplicitNoCa;
        params.use_authority_key_identifier_extension = true;
        params.not_before = not_before;
        params.not_after = not_after;
        let key = KeyPair::generate_for(&rcgen::PKCS_ECDSA_P256_SHA256)?;
        let cert = params.signed_by(&key, &ca)?;
        let folder = files::create_dir(&dir.join(who.folder()))?;
        files::create(&folder.join(CA), ca_pem.as_bytes(), 0o644)?;
        files::create(&folder.join(CERT), cert.pem().as_bytes(), 0o644)?;
        files::create(&folder.join(KEY), key.serialize_pem().as_bytes(), 0o600)?;
        files::create(&folder.join(TOKEN), format!("{token}\n").as_bytes(), 0o600)?;
        files::create(&folder.join(UNITS), format!("{units}\n").as_bytes(), 0o644)?;
        folders.push((who, folder));
    }
    files::create(&dir.join(README), readme(units).as_bytes(), 0o644)?;
    Ok(Issued {
        folders,
        ca_key: ca_key_path,
    })
}

const README: &str = "README.txt";

/// Refuse to overwrite earlier certificates, or (with `force`) remove them: only the
/// entries `issue` makes.
fn clear(dir: &Path, force: bool) -> anyhow::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(()); // a new folder
    };
    let ours: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            [CA_DIR, "coordinator", README].contains(&name)
                || name
                    .strip_prefix("unit-")
                    .is_some_and(|i| i.parse::<u32>().is_ok())
        })
        .collect();
    if let Some(first) = ours.first() {
        anyhow::ensure!(
            force,
            "{} holds certificates already ({}); give --force to replace them (every participant then needs its new folder)",
            dir.display(),
            first.display()
        );
    }
    for p in ours {
        if p.is_dir() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        }
        .with_context(|| format!("removing {}", p.display()))?;
    }
    Ok(())
}

/// Valid from an hour ago (clocks of the hosts differ a little) for [`VALID_DAYS`].
fn validity() -> anyhow::Result<(OffsetDateTime, OffsetDateTime)> {
    let now = OffsetDateTime::now_utc();
    let from = now.checked_sub(Duration::hours(1));
    let until = now.checked_add(Duration::days(VALID_DAYS));
    from.zip(until)
        .ok_or_else(|| anyhow::anyhow!("the clock reads {now}, out of range for a certificate"))
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn readme(units: u32) -> String {
    format!(
        "Certificates of one agritrain run (made by `coordinator certs`; docs/security.md).

ca/ca.key     the private key of this run's certificate authority. No participant needs
              it: keep it offline or delete it. Whoever holds it can make identities that
              every participant below accepts.
ca/ca.pem     the CA's certificate (the same as every folder's ca.pem).
coordinator/  the coordinator's identity: coordinator run ... --secure coordinator/
unit-0/ ... unit-{last}/
              one identity per unit of the train (unit 0 is the tractor). Copy unit-i/
              to the host that runs unit i and start its node with --secure unit-i/.

Each identity folder holds ca.pem (the CA), cert.pem (the participant's certificate,
common name agritrain-coordinator or agritrain-unit-<i>, for TLS client and server
use), key.pem (its private key), token (the run token shared by all participants, 64
hex digits) and units (the number of units, {units}: the access control is built for
it). key.pem and token must stay private to their owner (mode 0600; the programs refuse
them otherwise); copy the folders with their permissions (scp -p, rsync -a) over a
channel you trust. The certificates are valid for {VALID_DAYS} days.
",
        last = units - 1
    )
}
