//! Wire security with zenoh's own mechanisms (docs/security.md): a run's private CA and
//! one identity per participant ([`issue`]), mutual TLS against that CA, and access
//! control that confines each participant to its keys (`acl`), set up by `tls`.

mod acl;
mod files;
mod issue;
mod tls;

#[cfg(test)]
mod tests;

pub use issue::{issue, Issued, CA_DIR, VALID_DAYS};
pub(crate) use tls::apply;

use files::{CA, CERT, KEY, TOKEN, UNITS};
use std::path::{Path, PathBuf};
use x509_parser::certificate::X509Certificate;

/// Who an identity belongs to, as its certificate's common name says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Who {
    Coordinator,
    /// The node of unit i (0 = the tractor).
    Unit(u32),
}

const CN_PREFIX: &str = "agritrain-";

impl Who {
    /// The certificate's common name: `agritrain-coordinator`, `agritrain-unit-<i>`.
    pub fn common_name(self) -> String {
        format!("{CN_PREFIX}{}", self.folder())
    }

    /// Parse a common name made by [`Who::common_name`].
    pub fn from_common_name(cn: &str) -> Option<Who> {
        match cn.strip_prefix(CN_PREFIX)? {
            "coordinator" => Some(Who::Coordinator),
            rest => {
                let i = rest.strip_prefix("unit-")?;
                // Digits only: no sign, no leading zeros, so each unit has one name.
                let canonical =
                    i.bytes().all(|b| b.is_ascii_digit()) && (i == "0" || !i.starts_with('0'));
                canonical.then(|| i.parse().ok().map(Who::Unit)).flatten()
            }
        }
    }

    /// The identity's folder name in a certificates folder: `coordinator`, `unit-<i>`.
    pub fn folder(self) -> String {
        match self {
            Who::Coordinator => "coordinator".into(),
            Who::Unit(i) => format!("unit-{i}"),
        }
    }
}

impl std::fmt::Display for Who {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Who::Coordinator => f.write_str("the coordinator"),
            Who::Unit(i) => write!(f, "unit {i}"),
        }
    }
}

/// A participant's identity, read and checked from a folder made by [`issue`]: the run's
/// CA, its certificate and key, the run token and the train length.
#[derive(Clone)]
pub struct Identity {
    dir: PathBuf,
    who: Who,
    units: u32,
    token: [u8; 32],
    ca: Vec<u8>,
}

impl std::fmt::Debug for Identity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Identity")
            .field("dir", &self.dir)
            .field("who", &self.who)
            .field("units", &self.units)
            .finish_non_exhaustive()
    }
}

impl Identity {
    /// Read an identity folder. Errors name the file: missing or unreadable files, a
    /// key or token that its group or others may read, a certificate not issued by the
    /// folder's CA, expired, or not matching the key, a bad token or unit count.
    pub fn load(dir: &Path) -> anyhow::Result<Identity> {
        anyhow::ensure!(
            dir.is_dir(),
            "{} is not a folder (give an identity folder made by `coordinator certs`, e.g. certs/unit-0)",
            dir.display()
        );
        let dir =
            std::path::absolute(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
        let ca_pem = files::read(&dir, CA)?;
        let cert_pem = files::read(&dir, CERT)?;
        let key_pem = files::read_text(&dir, KEY, true)?;
        let token = parse_token(&dir, &files::read_text(&dir, TOKEN, true)?)?;
        let units = parse_units(&dir, &files::read_text(&dir, UNITS, false)?)?;

        let ca_der = pem_der(&dir, CA, &ca_pem)?;
        let cert_der = pem_der(&dir, CERT, &cert_pem)?;
        let ca = parse_cert(&dir, CA, &ca_der)?;
        let cert = parse_cert(&dir, CERT, &cert_der)?;
        let name = |f: &str| dir.join(f).display().to_string();
        anyhow::ensure!(ca.is_ca(), "{} is not a CA certificate", name(CA));
        anyhow::ensure!(
            signed_by(&cert, &ca),
            "{} was not issued by the CA of {} (a folder of another run?)",
            name(CERT),
            name(CA)
        );
        for (f, c) in [(CA, &ca), (CERT, &cert)] {
            anyhow::ensure!(
                c.validity().is_valid(),
                "{} is valid only from {} to {}; make new certificates with `coordinator certs --force`",
                name(f),
                c.validity().not_before,
                c.validity().not_after
            );
        }
        let key = rcgen::KeyPair::from_pem(&key_pem)
            .map_err(|e| anyhow::anyhow!("{}: not a private key: {e}", name(KEY)))?;
        anyhow::ensure!(
            key.public_key_raw() == cert.public_key().subject_public_key.data.as_ref(),
            "{} is not the key of {}",
            name(KEY),
            name(CERT)
        );
        let cn = cert
            .subject()
            .iter_common_name()
            .next()
            .and_then(|cn| cn.as_str().ok())
            .unwrap_or("");
        let who = Who::from_common_name(cn).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: the common name {cn:?} is neither agritrain-coordinator nor agritrain-unit-<i>",
                name(CERT)
            )
        })?;
        if let Who::Unit(i) = who {
            anyhow::ensure!(
                i < units,
                "{} is unit {i}'s, but {} says the certificates are for {units} units",
                name(CERT),
                name(UNITS)
            );
        }
        Ok(Identity {
            dir,
            who,
            units,
            token,
            ca: ca_der,
        })
    }

    /// Whose identity this is, from the certificate's common name.
    pub fn who(&self) -> Who {
        self.who
    }

    /// The run token shared by every participant of the run.
    pub fn token(&self) -> [u8; 32] {
        self.token
    }

    /// The number of units the certificates were made for (the access control covers them).
    pub fn units(&self) -> u32 {
        self.units
    }

    /// The folder it was read from (absolute).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Whether `other` belongs to the same run (issued by the same CA).
    pub fn same_run(&self, other: &Identity) -> bool {
        self.ca == other.ca
    }

    fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

fn pem_der(dir: &Path, file: &str, bytes: &[u8]) -> anyhow::Result<Vec<u8>> {
    let (_, pem) = x509_parser::pem::parse_x509_pem(bytes)
        .map_err(|e| anyhow::anyhow!("{}: not a PEM certificate: {e}", dir.join(file).display()))?;
    Ok(pem.contents)
}

fn parse_cert<'a>(dir: &Path, file: &str, der: &'a [u8]) -> anyhow::Result<X509Certificate<'a>> {
    x509_parser::parse_x509_certificate(der)
        .map(|(_, c)| c)
        .map_err(|e| {
            anyhow::anyhow!(
                "{}: not an X.509 certificate: {e}",
                dir.join(file).display()
            )
        })
}

/// Whether `ca`'s key signed `cert` (ECDSA P-256 with SHA-256, what [`issue`] makes).
fn signed_by(cert: &X509Certificate<'_>, ca: &X509Certificate<'_>) -> bool {
    use x509_parser::oid_registry::OID_SIG_ECDSA_WITH_SHA256;
    cert.signature_algorithm.algorithm == OID_SIG_ECDSA_WITH_SHA256
        && cert.issuer() == ca.subject()
        && ring::signature::UnparsedPublicKey::new(
            &ring::signature::ECDSA_P256_SHA256_ASN1,
            ca.public_key().subject_public_key.data.as_ref(),
        )
        .verify(
            cert.tbs_certificate.as_ref(),
            cert.signature_value.data.as_ref(),
        )
        .is_ok()
}

fn parse_token(dir: &Path, text: &str) -> anyhow::Result<[u8; 32]> {
    let t = text.trim();
    let bad = || {
        anyhow::anyhow!(
            "{}: a run token is 64 hex digits",
            dir.join(TOKEN).display()
        )
    };
    if t.len() != 64 || !t.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let mut out = [0u8; 32];
    for (i, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(&t[2 * i..2 * i + 2], 16).map_err(|_| bad())?;
    }
    Ok(out)
}

fn parse_units(dir: &Path, text: &str) -> anyhow::Result<u32> {
    match text.trim().parse::<u32>() {
        Ok(n) if n > 0 => Ok(n),
        _ => anyhow::bail!(
            "{}: {:?} is not a number of units (1 or more)",
            dir.join(UNITS).display(),
            text.trim()
        ),
    }
}
