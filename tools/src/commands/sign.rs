//! `snake keygen` and `snake sign`: the key pair that signs policy blobs, and signing blobs that
//! were made elsewhere or with another key (docs/security.md).

use std::path::PathBuf;

use crate::keys::{self, SignArgs};

#[derive(Debug, clap::Args)]
pub struct KeygenArgs {
    /// Directory for `policy.key` (the secret: keep it off the robot) and `policy.pub` (what the
    /// brain is built with).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct SignCommand {
    /// Policy blobs to sign in place (a signed one is signed again with this key).
    #[arg(required = true)]
    blobs: Vec<PathBuf>,
    #[command(flatten)]
    key: SignArgs,
}

pub fn keygen(args: &KeygenArgs) -> Result<(), crate::error::Error> {
    let (secret, public) = keys::generate(&args.out)?;
    println!("wrote {} (secret) and {} (public)", secret.display(), public.display());
    Ok(())
}

pub fn sign(args: &SignCommand) -> Result<(), crate::error::Error> {
    let signer = args.key.signer()?;
    for path in &args.blobs {
        let blob = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        snake_policy::blob::decode(keys::unsigned(&blob))
            .map_err(|e| format!("{}: not a policy blob ({e:?})", path.display()))?;
        std::fs::write(path, signer.sign(&blob)).map_err(|e| format!("{}: {e}", path.display()))?;
        println!("signed {} with {} (key id {})", path.display(), signer.name, keys::id(&signer.public()));
    }
    Ok(())
}
