//! The serialized FMU state: a self-contained, versioned byte blob.
//!
//! Layout: `postcard(Envelope)` followed by a CRC-32 (ISO-HDLC, little-endian) of
//! everything before it. The envelope names the format version (of the envelope and
//! the layer's state), a hash of the saved state's schema ([`schema_hash`]), the
//! model identifier and the GUID, so a blob from another model, another interface,
//! another layer version or another layout of the model's state is refused with a
//! clear message rather than misread. The payload is `postcard` of the instance's
//! whole state; postcard is not self-describing, and the GUID hashes the XML only,
//! so without the schema hash a rebuild whose model struct reorders two fields of
//! one type would read an old state with their values swapped.
//!
//! Format 1 (before the schema hash) is refused by its version.

use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::any::TypeId;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

const MAGIC: [u8; 8] = *b"NHWMMFMU";
/// Bumped whenever the envelope or the layer's part of the payload changes
/// incompatibly (2: the schema hash).
pub const FORMAT_VERSION: u16 = 2;
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
const SCHEMA_CRC: crc::Crc<u64> = crc::Crc::<u64>::new(&crc::CRC_64_ECMA_182);

/// What every format shares, read first: a blob of another format is refused by its
/// version before the rest is parsed.
#[derive(Serialize, Deserialize)]
struct Head {
    magic: [u8; 8],
    format: u16,
}

#[derive(Serialize, Deserialize)]
struct Envelope {
    head: Head,
    schema: u64,
    model_identifier: String,
    guid: String,
    payload: Vec<u8>,
}

/// A hash of `T`'s serde layout: the names, order and types of the fields of every
/// struct that a `T` holds, as serde-reflection traces `T`'s `Deserialize` (so also
/// through `#[serde(into, try_from)]` proxies and past skipped fields: what the bytes
/// hold). It changes when a field of the saved model is added, removed, renamed,
/// moved or retyped. Enums: all variants of `T` itself; of an enum inside `T`, the
/// variants one trace reaches (serde-reflection completes nested enums only when each
/// is traced on its own, and `T`'s are not known here), so a change within a later
/// variant of a nested enum is not seen. serde-reflection names containers by their
/// serde name alone: two structs of one name in a state are refused (`Err`, so
/// `fmi2GetFMUstate` fails and the FMU's state tests fail). Computed once per type and
/// process.
pub fn schema_hash<T: DeserializeOwned + 'static>() -> Result<u64, String> {
    static HASHES: OnceLock<Mutex<HashMap<TypeId, u64>>> = OnceLock::new();
    let hashes = HASHES.get_or_init(Default::default);
    let id = TypeId::of::<T>();
    if let Some(h) = hashes.lock().ok().and_then(|m| m.get(&id).copied()) {
        return Ok(h);
    }
    let h = trace::<T>()?;
    if let Ok(mut m) = hashes.lock() {
        m.insert(id, h);
    }
    Ok(h)
}

/// [`schema_hash`], computed.
fn trace<T: DeserializeOwned>() -> Result<u64, String> {
    use serde_reflection::{Samples, Tracer, TracerConfig};
    let samples = Samples::new();
    let mut tracer = Tracer::new(TracerConfig::default());
    let (top, _) = tracer
        .trace_type::<T>(&samples)
        .map_err(|e| format!("cannot trace the FMU state's layout: {e}"))?;
    // the nested enums' missing variants are the limit documented above
    let registry = tracer.registry_unchecked();
    let bytes = postcard::to_stdvec(&(top, registry))
        .map_err(|e| format!("cannot encode the FMU state's layout: {e}"))?;
    Ok(SCHEMA_CRC.checksum(&bytes))
}

/// Encodes `payload` for the model `identifier` with interface `guid`.
pub fn encode<T: Serialize + DeserializeOwned + 'static>(
    identifier: &str,
    guid: &str,
    payload: &T,
) -> Result<Vec<u8>, String> {
    let envelope = Envelope {
        head: Head {
            magic: MAGIC,
            format: FORMAT_VERSION,
        },
        schema: schema_hash::<T>()?,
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

/// Decodes a blob made by [`encode`] for the same model, interface and layout.
pub fn decode<T: DeserializeOwned + 'static>(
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
    let not_ours = |e: postcard::Error| {
        format!("the serialized FMU state is not an FMU state of this project: {e}")
    };
    let (head, _): (Head, _) = postcard::take_from_bytes(body).map_err(not_ours)?;
    if head.magic != MAGIC {
        return Err(
            "the serialized FMU state is not an FMU state of this project (bad magic)".into(),
        );
    }
    if head.format != FORMAT_VERSION {
        return Err(format!(
            "the serialized FMU state has format version {}, this FMU reads version {FORMAT_VERSION} only: it was saved by another build of the FMU, whose state has another layout",
            head.format
        ));
    }
    let envelope: Envelope = postcard::from_bytes(body).map_err(not_ours)?;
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
    let schema = schema_hash::<T>()?;
    if envelope.schema != schema {
        return Err(format!(
            "the serialized FMU state was saved with state layout {:016x}, this build of {identifier} has layout {schema:016x}: the model's saved fields changed, and the old bytes would be misread",
            envelope.schema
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

    fn sealed(envelope: &impl Serialize) -> Vec<u8> {
        let mut bytes = postcard::to_stdvec(envelope).unwrap();
        let crc = CRC.checksum(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        bytes
    }

    #[test]
    fn refuses_other_format_version() {
        let envelope = Envelope {
            head: Head {
                magic: MAGIC,
                format: FORMAT_VERSION + 1,
            },
            schema: schema_hash::<u32>().unwrap(),
            model_identifier: "M".into(),
            guid: "{g}".into(),
            payload: postcard::to_stdvec(&1u32).unwrap(),
        };
        assert!(decode::<u32>("M", "{g}", &sealed(&envelope))
            .unwrap_err()
            .contains("format version 3, this FMU reads version 2 only"));
    }

    mod before {
        /// A saved model ...
        #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
        pub struct Saved {
            pub a: f64,
            pub b: f64,
            pub mode: super::Mode,
        }
    }
    mod after {
        /// ... and the next build's, with two fields of one type swapped.
        #[derive(serde::Serialize, serde::Deserialize)]
        pub struct Saved {
            pub b: f64,
            pub a: f64,
            pub mode: super::Mode,
        }
    }
    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    enum Mode {
        Off,
        On { level: u8 },
    }
    #[derive(serde::Serialize, serde::Deserialize)]
    enum ModeRenamed {
        Off,
        On { gain: u8 },
    }

    #[test]
    fn refuses_a_state_of_another_layout() {
        let old = before::Saved {
            a: 1.0,
            b: 2.0,
            mode: Mode::On { level: 3 },
        };
        let blob = encode("M", "{g}", &old).unwrap();
        assert_eq!(decode::<before::Saved>("M", "{g}", &blob).unwrap(), old);
        // postcard alone would read the swapped fields without a word
        let r = payload_range(&blob).unwrap();
        let misread: after::Saved = postcard::from_bytes(&blob[r]).unwrap();
        assert_eq!((misread.a, misread.b), (2.0, 1.0));
        let e = decode::<after::Saved>("M", "{g}", &blob).err().unwrap();
        assert!(e.contains("the model's saved fields changed"), "{e}");
        // a renamed field inside the saved enum's second variant changes the hash too
        let (h, renamed) = (
            schema_hash::<Mode>().unwrap(),
            schema_hash::<ModeRenamed>().unwrap(),
        );
        assert_ne!(h, renamed);
        assert_eq!(h, schema_hash::<Mode>().unwrap());
        assert_ne!(
            schema_hash::<before::Saved>().unwrap(),
            schema_hash::<after::Saved>().unwrap()
        );
    }
}
