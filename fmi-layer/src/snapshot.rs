//! The serialized FMU state: a self-contained, versioned byte blob.
//!
//! Layout: `postcard(Envelope)` followed by a CRC-32 (ISO-HDLC, little-endian) of
//! everything before it. The envelope names the format version, the model
//! identifier and the GUID, so a blob from another model, another interface or an
//! incompatible layer version is refused with a clear message rather than
//! misread. The payload is `postcard` of the instance's whole state.

use serde::{de::DeserializeOwned, Deserialize, Serialize};

const MAGIC: [u8; 8] = *b"NHWMMFMU";
/// Bumped whenever the payload layout changes incompatibly.
pub const FORMAT_VERSION: u16 = 1;
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

#[derive(Serialize, Deserialize)]
struct Envelope {
    magic: [u8; 8],
    format: u16,
    model_identifier: String,
    guid: String,
    payload: Vec<u8>,
}

/// Encodes `payload` for the model `identifier` with interface `guid`.
pub fn encode<T: Serialize>(identifier: &str, guid: &str, payload: &T) -> Result<Vec<u8>, String> {
    let envelope = Envelope {
        magic: MAGIC,
        format: FORMAT_VERSION,
        model_identifier: identifier.to_owned(),
        guid: guid.to_owned(),
        payload: postcard::to_stdvec(payload)
            .map_err(|e| format!("cannot encode the FMU state: {e}"))?,
    };
    let mut bytes =
        postcard::to_stdvec(&envelope).map_err(|e| format!("cannot encode the FMU state: {e}"))?;
    let crc = CRC.checksum(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    Ok(bytes)
}

/// Decodes a blob made by [`encode`] for the same model and interface.
pub fn decode<T: DeserializeOwned>(
    identifier: &str,
    guid: &str,
    bytes: &[u8],
) -> Result<T, String> {
    let Some(split) = bytes.len().checked_sub(4) else {
        return Err(format!(
            "the serialized FMU state is {} bytes long: too short to be one",
            bytes.len()
        ));
    };
    let (body, crc) = bytes.split_at(split);
    if CRC.checksum(body).to_le_bytes() != crc {
        return Err("the serialized FMU state is corrupt or truncated (checksum mismatch)".into());
    }
    let envelope: Envelope = postcard::from_bytes(body).map_err(|e| {
        format!("the serialized FMU state is not an FMU state of this project: {e}")
    })?;
    if envelope.magic != MAGIC {
        return Err(
            "the serialized FMU state is not an FMU state of this project (bad magic)".into(),
        );
    }
    if envelope.format != FORMAT_VERSION {
        return Err(format!(
            "the serialized FMU state has format version {}, this FMU reads version {FORMAT_VERSION}",
            envelope.format
        ));
    }
    if envelope.model_identifier != identifier {
        return Err(format!(
            "the serialized FMU state belongs to model {}, not {identifier}",
            envelope.model_identifier
        ));
    }
    if envelope.guid != guid {
        return Err(format!(
            "the serialized FMU state was saved by {identifier} with GUID {}, this FMU has GUID {guid}: the interface changed",
            envelope.guid
        ));
    }
    postcard::from_bytes(&envelope.payload)
        .map_err(|e| format!("the serialized FMU state payload is unreadable: {e}"))
}

/// Where the payload lies in a blob made by [`encode`] (it is the envelope's last
/// field, so it ends where the checksum begins). For tests that craft states.
pub fn payload_range(bytes: &[u8]) -> Result<std::ops::Range<usize>, String> {
    let body = &bytes[..bytes.len().saturating_sub(4)];
    let envelope: Envelope =
        postcard::from_bytes(body).map_err(|e| format!("not an FMU state: {e}"))?;
    Ok(body.len() - envelope.payload.len()..body.len())
}

/// Rewrites the checksum of a blob whose payload was edited in place (same
/// length), so tests can feed a decoder well-formed nonsense.
pub fn reseal(bytes: &mut [u8]) {
    let Some(split) = bytes.len().checked_sub(4) else {
        return;
    };
    let crc = CRC.checksum(&bytes[..split]);
    bytes[split..].copy_from_slice(&crc.to_le_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let blob = encode("M", "{g}", &(1.5f64, vec![1u8, 2])).unwrap();
        let back: (f64, Vec<u8>) = decode("M", "{g}", &blob).unwrap();
        assert_eq!(back, (1.5, vec![1, 2]));
    }

    #[test]
    fn refuses_other_model_guid_corruption_and_truncation() {
        let blob = encode("M", "{g}", &42u32).unwrap();
        assert!(decode::<u32>("N", "{g}", &blob)
            .unwrap_err()
            .contains("belongs to model M"));
        assert!(decode::<u32>("M", "{h}", &blob)
            .unwrap_err()
            .contains("interface changed"));
        let mut flipped = blob.clone();
        flipped[3] ^= 0x40;
        assert!(decode::<u32>("M", "{g}", &flipped)
            .unwrap_err()
            .contains("checksum"));
        assert!(decode::<u32>("M", "{g}", &blob[..blob.len() - 1]).is_err());
        assert!(decode::<u32>("M", "{g}", &[])
            .unwrap_err()
            .contains("too short"));
    }

    #[test]
    fn a_resealed_edit_passes_the_checksum() {
        let mut blob = encode("M", "{g}", &7u8).unwrap();
        let r = payload_range(&blob).unwrap();
        assert_eq!(r.len(), 1);
        blob[r.start] = 9;
        assert!(decode::<u8>("M", "{g}", &blob).is_err());
        reseal(&mut blob);
        assert_eq!(decode::<u8>("M", "{g}", &blob).unwrap(), 9);
    }

    #[test]
    fn refuses_other_format_version() {
        let envelope = Envelope {
            magic: MAGIC,
            format: FORMAT_VERSION + 1,
            model_identifier: "M".into(),
            guid: "{g}".into(),
            payload: postcard::to_stdvec(&1u32).unwrap(),
        };
        let mut bytes = postcard::to_stdvec(&envelope).unwrap();
        let crc = CRC.checksum(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        assert!(decode::<u32>("M", "{g}", &bytes)
            .unwrap_err()
            .contains("format version"));
    }
}
