//! Policy signing keys (docs/security.md): the files `snake keygen` writes, and the development pair
//! that signs when no key is given.
//!
//! A key file holds 64 hex digits and a newline: the secret seed (`policy.key`) or the public key
//! (`policy.pub`).

use std::path::{Path, PathBuf};

use snake_policy::PolicyKey;
use snake_policy::signed::{self, SigningKey};

/// What signs the blobs a command writes.
#[derive(Debug, clap::Args)]
pub struct SignArgs {
    /// Secret key that signs the policy blob (`snake keygen` writes one); default: the development
    /// key, whose secret is public (for simulators and tests only).
    #[arg(long)]
    pub key: Option<PathBuf>,
}

/// Which key a brain trusts.
#[derive(Debug, Clone, clap::Args)]
pub struct TrustArgs {
    /// Public key a policy blob must be signed with (`snake keygen`'s `policy.pub`); default: the
    /// development key.
    #[arg(long)]
    pub policy_key: Option<PathBuf>,
}

/// A key pair that signs blobs, and what to call it in messages.
#[derive(Debug)]
pub struct Signer {
    key: SigningKey,
    /// "the development key" or the file's path.
    pub name: String,
}

impl SignArgs {
    /// The signer: the key file, or the development pair.
    pub fn signer(&self) -> Result<Signer, String> {
        match &self.key {
            None => Ok(Signer { key: PolicyKey::development_signer(), name: DEVELOPMENT.into() }),
            Some(path) => {
                let seed = read_hex(path, "a secret key (snake keygen's policy.key)")?;
                Ok(Signer { key: SigningKey::from_bytes(&seed), name: path.display().to_string() })
            }
        }
    }
}

impl TrustArgs {
    /// The trusted public key, and what to call it.
    pub fn key(&self) -> Result<(PolicyKey, String), String> {
        match &self.policy_key {
            None => Ok((PolicyKey::DEVELOPMENT, DEVELOPMENT.into())),
            Some(path) => Ok((
                PolicyKey(read_hex(path, "a public key (snake keygen's policy.pub)")?),
                path.display().to_string(),
            )),
        }
    }
}

/// How the development key is named wherever it is used.
pub const DEVELOPMENT: &str = "the development key (its secret is public: not for a real robot)";

impl Signer {
    /// `blob` with its signature trailer; a blob that already has one is signed again.
    pub fn sign(&self, blob: &[u8]) -> Vec<u8> {
        let bare = unsigned(blob);
        [bare, &signed::trailer(bare, &self.key)[..]].concat()
    }

    /// The public key brains must trust for what this signs.
    pub fn public(&self) -> PolicyKey {
        PolicyKey::of(&self.key)
    }
}

/// `blob` without its signature trailer, if it has one (the bytes before it decode as a blob).
pub fn unsigned(blob: &[u8]) -> &[u8] {
    let Some(split) = blob.len().checked_sub(signed::TRAILER_BYTES) else { return blob };
    let (bare, trailer) = blob.split_at(split);
    let signed = trailer.starts_with(&signed::MAGIC) && snake_policy::blob::decode(bare).is_ok();
    if signed { bare } else { blob }
}

/// Writes a fresh key pair into `dir` as `policy.key` (owner-only) and `policy.pub`, refusing to
/// overwrite either.
pub fn generate(dir: &Path) -> Result<(PathBuf, PathBuf), String> {
    let mut seed = [0u8; 32];
    getrandom::fill(&mut seed).map_err(|e| format!("no randomness from the system: {e}"))?;
    let public = PolicyKey::of(&SigningKey::from_bytes(&seed));
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (secret_file, public_file) = (dir.join("policy.key"), dir.join("policy.pub"));
    for path in [&secret_file, &public_file] {
        if path.exists() {
            return Err(format!("{} exists: a key is not overwritten (delete it first)", path.display()));
        }
    }
    write_new(&secret_file, &hex(&seed), 0o600)?;
    write_new(&public_file, &hex(&public.0), 0o644)?;
    Ok((secret_file, public_file))
}

fn write_new(path: &Path, text: &str, mode: u32) -> Result<(), String> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(mode)
        .open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(file, "{text}").map_err(|e| format!("{}: {e}", path.display()))
}

/// A key's id as the signature trailer carries it, in hex.
pub fn id(key: &PolicyKey) -> String {
    hex(&key.id())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The 32 bytes written as 64 hex digits in `path`.
fn read_hex(path: &Path, what: &str) -> Result<[u8; 32], String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    signed::parse_hex32(&text).ok_or_else(|| {
        format!("{}: expected {what}: 64 hex digits, found {} characters", path.display(), text.trim().len())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_generated_pair_signs_what_its_public_file_verifies_and_is_not_overwritten() {
        let dir = std::env::temp_dir().join(format!("snake-keygen-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (secret, public) = generate(&dir).unwrap();
        assert!(generate(&dir).unwrap_err().contains("exists"));
        let signer = SignArgs { key: Some(secret) }.signer().unwrap();
        let (trusted, _) = TrustArgs { policy_key: Some(public) }.key().unwrap();
        assert_eq!(signer.public(), trusted);
        assert_ne!(trusted, PolicyKey::DEVELOPMENT);
        let blob = include_bytes!("../../firmware/policy/golden/n5_h16.blob");
        let once = signer.sign(blob);
        assert_eq!(signed::open(&once, &trusted), Ok(&blob[..]));
        assert_eq!(signer.sign(&once), once, "signing a signed blob signs the bare blob again");
        assert_eq!(unsigned(&once), blob);
        std::fs::write(dir.join("bad.pub"), "12ab\n").unwrap();
        let err = TrustArgs { policy_key: Some(dir.join("bad.pub")) }.key().unwrap_err();
        assert!(err.contains("64 hex digits, found 4"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
