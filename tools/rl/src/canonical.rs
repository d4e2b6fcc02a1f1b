//! safetensors files whose bytes depend only on their contents: the crate writes its `__metadata__`
//! from a `HashMap`, whose order changes from one run to the next, so the same weights exported twice
//! gave two files. Here the header's keys are put in order (serde_json's maps are sorted), so an
//! unchanged policy or checkpoint is an unchanged file (`experiments/run.sh` keeps evaluations of an
//! unchanged file).

use std::collections::HashMap;

use safetensors::SafeTensorError;
use safetensors::tensor::View;

/// [`safetensors::serialize`], its header's keys in order.
pub(crate) fn serialize<'a, V: View + 'a>(
    views: impl IntoIterator<Item = (&'a str, V)>,
    metadata: Option<HashMap<String, String>>,
) -> Result<Vec<u8>, SafeTensorError> {
    sorted(&safetensors::serialize(views, metadata)?)
}

/// The file's 8-byte header length, its JSON header and its data, the header re-written sorted and
/// padded with spaces to a multiple of 8 bytes, as the crate pads it.
fn sorted(bytes: &[u8]) -> Result<Vec<u8>, SafeTensorError> {
    let (len, rest) = bytes.split_first_chunk::<8>().ok_or(SafeTensorError::HeaderTooSmall)?;
    let len = usize::try_from(u64::from_le_bytes(*len)).map_err(|_| SafeTensorError::HeaderTooLarge)?;
    let (header, data) = rest.split_at_checked(len).ok_or(SafeTensorError::InvalidHeaderLength)?;
    let value: serde_json::Value = serde_json::from_slice(header).map_err(SafeTensorError::JsonError)?;
    let mut json = serde_json::to_vec(&value).map_err(SafeTensorError::JsonError)?;
    json.resize(json.len().next_multiple_of(8), b' ');
    let mut out = Vec::with_capacity(8 + json.len() + data.len());
    out.extend((json.len() as u64).to_le_bytes());
    out.extend(json);
    out.extend(data);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use safetensors::{Dtype, SafeTensors, tensor::TensorView};

    use super::*;

    #[test]
    fn the_same_contents_give_the_same_bytes_and_read_back() {
        let data: Vec<u8> = (0..24).collect();
        let file = || {
            let metadata = (0..8).map(|k| (format!("key{k}"), format!("value {k}"))).collect();
            let view = TensorView::new(Dtype::F32, vec![2, 3], &data).unwrap_or_else(|e| panic!("{e}"));
            serialize([("t", view)], Some(metadata)).unwrap_or_else(|e| panic!("{e}"))
        };
        let first = file();
        assert!((0..20).all(|_| file() == first), "one file for one content");
        let back = SafeTensors::deserialize(&first).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.tensor("t").map(|t| t.data().to_vec()).ok(), Some(data.clone()));
        let (_, header) = SafeTensors::read_metadata(&first).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(header.metadata().as_ref().map(|m| m.len()), Some(8));
    }
}
