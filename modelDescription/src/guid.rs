//! A GUID that is a fingerprint of the interface: an importer compares it with the one the
//! binary reports, so it must change whenever the description changes and only then.

use uuid::Uuid;

use crate::{model::ModelInfo, Error};

/// Namespace of this project's GUIDs, so equal XML from another generator gets another GUID.
const NAMESPACE: Uuid = Uuid::from_u128(0x6e68_776d_6d2d_666d_692d_6775_6964_0001);

impl ModelInfo {
    /// `{xxxxxxxx-xxxx-5xxx-xxxx-xxxxxxxxxxxx}`: UUID v5 of the XML generated with `guid=""`.
    /// Deterministic (no timestamps in the XML); fails like [`ModelInfo::to_xml`].
    pub fn guid(&self) -> Result<String, Error> {
        self.validate().map_err(Error::Invalid)?;
        self.content_guid()
    }

    /// [`ModelInfo::guid`] of an already validated description.
    pub(crate) fn content_guid(&self) -> Result<String, Error> {
        let xml = self.render("")?;
        let uuid = Uuid::new_v5(&NAMESPACE, xml.as_bytes());
        Ok(format!("{{{}}}", uuid.hyphenated()))
    }
}
