//! One recording session's SD cards, decoded, calibrated and put on the base
//! station's clock: the join between the per-node stages (protocol, calib)
//! and fusion, which needs every node on one time grid.
//!
//! Each node stamps samples with its own drifting 1 ms counter. The beacons it
//! logged ([`inkine_protocol::Meta::BeaconSync`]) give the map to base-station
//! time ([`inkine_protocol::Aligner`]); [`inkine_fusion::kinetics::grid::on_grid`] then
//! resamples a node onto any grid of base-station instants.

use inkine_calib::{CalibrationSet, NodeStream, StreamError, StreamSettings, assemble_all};
use inkine_protocol::{Aligner, Alignment, LogAccount, LogDecoder, TimedRecord};
use std::io::Read;

/// Why a session could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// Reading a card failed.
    #[error("reading card {card}: {source}")]
    Io {
        /// Index of the card in the order given.
        card: usize,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A node's records could not be calibrated.
    #[error("node {node}: {source}")]
    Stream {
        /// The node.
        node: u8,
        /// Why.
        source: StreamError,
    },
    /// A node logged no beacon, so its clock cannot be put on the base station's.
    #[error("node {node} logged no beacon: its clock cannot be aligned")]
    NoBeacons {
        /// The node.
        node: u8,
    },
    /// A node's stream is too short to resample.
    #[error("node {node} has {samples} samples, at least 2 are needed")]
    TooShort {
        /// The node.
        node: u8,
        /// Samples in its stream.
        samples: usize,
    },
}

/// Every card of a session, decoded, with the clocks fitted on the beacons.
#[derive(Debug, Clone)]
pub struct DecodedSession {
    /// All records of all cards, in card order.
    pub records: Vec<TimedRecord>,
    /// The decoder's account of each card, in the order given.
    pub accounts: Vec<LogAccount>,
    /// Each node's clock against the base station's.
    pub alignment: Alignment,
}

/// Decodes every card, streaming, and fits each node's clock on its beacons.
pub fn decode_cards<R: Read>(
    cards: impl IntoIterator<Item = R>,
) -> Result<DecodedSession, SessionError> {
    let mut aligner = Aligner::default();
    let mut records = Vec::new();
    let mut accounts = Vec::new();
    for (card, reader) in cards.into_iter().enumerate() {
        let mut decoder = LogDecoder::new(reader);
        for r in decoder.records() {
            let r = r.map_err(|source| SessionError::Io { card, source })?;
            aligner.observe(&r);
            records.push(r);
        }
        accounts.push(
            decoder
                .finish()
                .map_err(|source| SessionError::Io { card, source })?,
        );
    }
    Ok(DecodedSession {
        records,
        accounts,
        alignment: aligner.finish(),
    })
}

/// A node's calibrated 1 kHz stream with the base-station time of every sample.
#[derive(Debug, Clone)]
pub struct AlignedStream {
    /// The calibrated stream (node time).
    pub stream: NodeStream,
    /// Base-station time of each sample, ms.
    pub base_ms: Vec<f64>,
}

/// Calibrates every node of a session and places its samples on the base
/// station's clock. Nodes are returned in id order.
pub fn aligned_streams(
    session: &DecodedSession,
    calibrations: &CalibrationSet,
    settings: &StreamSettings,
) -> Result<Vec<AlignedStream>, SessionError> {
    assemble_all(&session.records, calibrations, settings)
        .into_iter()
        .map(|(node, stream)| {
            let stream = stream.map_err(|source| SessionError::Stream { node, source })?;
            let clock = session
                .alignment
                .node(node)
                .ok_or(SessionError::NoBeacons { node })?;
            if stream.samples.len() < 2 {
                return Err(SessionError::TooShort {
                    node,
                    samples: stream.samples.len(),
                });
            }
            let base_ms = stream
                .samples
                .iter()
                .map(|s| clock.to_base_ms(s.time_ms))
                .collect();
            Ok(AlignedStream { stream, base_ms })
        })
        .collect()
}

impl AlignedStream {
    /// The node id.
    pub fn node(&self) -> u8 {
        self.stream.node
    }

    /// Index of the last sample at or before `base_ms` (clamped to the stream).
    pub fn index_at(&self, base_ms: f64) -> usize {
        self.base_ms
            .partition_point(|&t| t <= base_ms)
            .saturating_sub(1)
    }
}
