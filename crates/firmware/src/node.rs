//! The background half: radio commands and beacons, the card writer, block
//! requests and erases. [`Background::service`] does a bounded amount of
//! work per call and is preempted by the tick at any point, so nothing here
//! can disturb sampling: it takes the shared state only for short copies.

use crate::logger::{BlockStore, Logged, PendingBlock, WriteStep, Writer};
use crate::radio::{Radio, decode_padded};
use crate::schedule::MIN_COMPASS_PERIOD_MS;
use crate::shared::{Shared, SharedAccess};
use inkine_protocol::radio::{BROADCAST, CHUNK_LEN, CHUNKS_PER_BLOCK};
use inkine_protocol::{
    AckStatus, BLOCK_LEN, Command, ConfigKey, Frame, MAX_FRAME_LEN, Meta, NodeStatus,
};

/// Frames handled per service call at most (the beacon rate is 1 per 5 ms).
const RX_PER_SERVICE: usize = 4;
/// Acks and status frames waiting for the radio.
const TX_QUEUE: usize = 4;

/// What one service call did (the host port charges card time for writes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Activity {
    /// Frames received (any kind).
    pub received: u8,
    /// Frames transmitted.
    pub transmitted: u8,
    /// Sectors written (blocks or erase blanks).
    pub sectors_written: u8,
    /// Sectors read (block requests).
    pub sectors_read: u8,
}

struct Transfer {
    sequence: u32,
    next_chunk: u8,
    data: [u8; BLOCK_LEN],
}

/// The background half of the node.
pub struct Background<S, R> {
    writer: Writer<S>,
    radio: R,
    transfer: Option<Transfer>,
    erase: Option<(u32, u32)>,
    tx: heapless::Deque<Frame, TX_QUEUE>,
    last_command: Option<(u8, AckStatus)>,
    beacon_count: u32,
    take_buf_unused: PendingBlock,
}

impl<S: BlockStore, R: Radio> Background<S, R> {
    /// Wraps the card writer and the radio.
    pub fn new(writer: Writer<S>, radio: R) -> Self {
        Self {
            writer,
            radio,
            transfer: None,
            erase: None,
            tx: heapless::Deque::new(),
            last_command: None,
            beacon_count: 0,
            take_buf_unused: PendingBlock::new(),
        }
    }

    /// The card writer.
    pub fn writer(&self) -> &Writer<S> {
        &self.writer
    }

    /// The card writer, mutably.
    pub fn writer_mut(&mut self) -> &mut Writer<S> {
        &mut self.writer
    }

    /// The radio.
    pub fn radio(&self) -> &R {
        &self.radio
    }

    /// Splits into the card writer and the radio.
    pub fn into_parts(self) -> (Writer<S>, R) {
        (self.writer, self.radio)
    }

    /// The radio, mutably.
    pub fn radio_mut(&mut self) -> &mut R {
        &mut self.radio
    }

    /// Whether a block transfer is still sending chunks.
    pub fn transferring(&self) -> bool {
        self.transfer.is_some()
    }

    /// Whether an erase is in progress.
    pub fn erasing(&self) -> bool {
        self.erase.is_some()
    }

    /// One round of background work: receive, transmit one frame, write or
    /// erase one sector.
    pub fn service<const N: usize>(&mut self, shared: &impl SharedAccess<N>) -> Activity {
        let mut act = Activity::default();
        let mut buf = [0u8; MAX_FRAME_LEN];
        for _ in 0..RX_PER_SERVICE {
            let Ok(Some(rx)) = self.radio.receive(&mut buf) else {
                break;
            };
            act.received += 1;
            let len = rx.len.min(MAX_FRAME_LEN);
            match decode_padded(&buf[..len]) {
                Ok(frame) => self.handle(frame, rx.node_time_ms, shared, &mut act),
                Err(_) => {
                    shared.with(|s| s.stats.bad_frames = s.stats.bad_frames.saturating_add(1))
                }
            }
        }

        if let Some(frame) = self.tx.pop_front() {
            self.send(&frame, &mut act);
        } else if let Some(t) = &mut self.transfer {
            let c = usize::from(t.next_chunk);
            let mut data = [0u8; CHUNK_LEN];
            data.copy_from_slice(&t.data[c * CHUNK_LEN..(c + 1) * CHUNK_LEN]);
            let frame = Frame::BlockChunk {
                node: shared.with(|s| s.config.node_id),
                sequence: t.sequence,
                chunk: t.next_chunk,
                data,
            };
            t.next_chunk += 1;
            if t.next_chunk >= CHUNKS_PER_BLOCK {
                self.transfer = None;
            }
            self.send(&frame, &mut act);
        }

        if let Some((cursor, end)) = self.erase {
            if cursor < end {
                match self.writer.blank(cursor) {
                    Ok(true) => {
                        self.erase = Some((cursor + 1, end));
                        act.sectors_written += 1;
                    }
                    Ok(false) => {}
                    // Retried next round.
                    Err(_) => act.sectors_written += 1,
                }
            } else {
                self.erase = None;
                self.writer.restart();
                shared.with(|s| {
                    s.log.restart(0);
                    s.stats.blocks_written = 0;
                });
            }
        } else {
            shared.with(|s| {
                if !s.sampling {
                    s.log.settle(s.config.node_id, s.now_ms);
                }
            });
            self.write_step(shared, &mut act);
        }
        act
    }

    fn write_step<const N: usize>(&mut self, shared: &impl SharedAccess<N>, act: &mut Activity) {
        let step = self.writer.step(|out| shared.with(|s| s.log.take(out)));
        match step {
            WriteStep::Idle => {}
            WriteStep::Wrote(seq) => {
                act.sectors_written += 1;
                shared.with(|s| s.stats.blocks_written = seq.wrapping_add(1));
            }
            WriteStep::CardFull { records } => shared.with(|s| {
                s.stats.card_full_lost = s.stats.card_full_lost.saturating_add(records);
                s.log.count_lost(records);
            }),
            WriteStep::Failed => act.sectors_written += 1,
            WriteStep::Busy => {}
        }
    }

    fn send(&mut self, frame: &Frame, act: &mut Activity) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = frame.encode(&mut buf);
        if self.radio.transmit(&buf[..n]).is_ok() {
            act.transmitted += 1;
        }
    }

    fn queue(&mut self, frame: Frame) {
        // A full queue drops the oldest: the base station retries commands.
        if self.tx.is_full() {
            self.tx.pop_front();
        }
        let _ = self.tx.push_back(frame);
    }

    fn status<const N: usize>(s: &Shared<N>) -> Frame {
        Frame::Status(NodeStatus {
            node: s.config.node_id,
            sampling: s.sampling,
            node_time_ms: s.now_ms,
            blocks_written: s.stats.blocks_written,
            records_lost: s.records_lost(),
            battery_mv: s.battery_mv,
        })
    }

    fn handle<const N: usize>(
        &mut self,
        frame: Frame,
        rx_time: Option<u32>,
        shared: &impl SharedAccess<N>,
        act: &mut Activity,
    ) {
        match frame {
            Frame::Beacon { base_time_ms, seq } => shared.with(|s| {
                if !s.sampling {
                    self.beacon_count = 0;
                    return;
                }
                let at = rx_time.unwrap_or(s.now_ms);
                s.stats.beacons_received = s.stats.beacons_received.saturating_add(1);
                let divider = u32::from(s.config.beacon_log_divider.max(1));
                if self.beacon_count.is_multiple_of(divider) {
                    let meta = Meta::BeaconSync {
                        base_time_ms,
                        beacon_seq: seq,
                    };
                    if s.log_meta_at(at, meta) == Logged::Ok {
                        s.stats.beacons_logged = s.stats.beacons_logged.saturating_add(1);
                    }
                }
                self.beacon_count = self.beacon_count.wrapping_add(1);
            }),
            Frame::Command {
                target,
                cmd_seq,
                command,
            } => {
                let node = shared.with(|s| s.config.node_id);
                if target != node && target != BROADCAST {
                    return;
                }
                // A repeated sequence number is the base station retrying
                // after a lost ack: answer again, do not act twice.
                let status = match self.last_command {
                    Some((last, status)) if last == cmd_seq => status,
                    _ => {
                        let st = self.execute(command, shared, act);
                        self.last_command = Some((cmd_seq, st));
                        st
                    }
                };
                let node = shared.with(|s| s.config.node_id);
                self.queue(Frame::Ack {
                    node,
                    cmd_seq,
                    status,
                });
                let st = shared.with(|s| Self::status(s));
                self.queue(st);
            }
            // Other nodes' traffic.
            Frame::Ack { .. } | Frame::Status(_) | Frame::BlockChunk { .. } => {}
        }
    }

    fn execute<const N: usize>(
        &mut self,
        command: Command,
        shared: &impl SharedAccess<N>,
        act: &mut Activity,
    ) -> AckStatus {
        let erasing = self.erase.is_some();
        match command {
            Command::StartSampling => shared.with(|s| {
                if erasing {
                    AckStatus::Busy
                } else {
                    if !s.sampling {
                        self.beacon_count = 0;
                    }
                    s.start_sampling();
                    AckStatus::Ok
                }
            }),
            Command::StopSampling => shared.with(|s| {
                s.stop_sampling();
                AckStatus::Ok
            }),
            Command::Reconfigure { key, value } => shared.with(|s| reconfigure(s, key, value)),
            Command::EraseLog => {
                if erasing {
                    return AckStatus::Busy;
                }
                if shared.with(|s| s.sampling) {
                    return AckStatus::Rejected;
                }
                self.transfer = None;
                // The stopped log may still have blocks queued: they belong
                // to the log being erased.
                let mut sink = core::mem::take(&mut self.take_buf_unused);
                while shared.with(|s| s.log.take(&mut sink)) {}
                self.take_buf_unused = sink;
                let end = self.writer.written();
                self.erase = Some((0, end));
                AckStatus::Ok
            }
            Command::RequestBlock { sequence } => {
                if erasing || self.transfer.is_some() {
                    return AckStatus::Busy;
                }
                if sequence >= self.writer.written() {
                    return AckStatus::NotFound;
                }
                let mut data = [0u8; BLOCK_LEN];
                act.sectors_read += 1;
                match self.writer.read(sequence, &mut data) {
                    Ok(()) => {
                        self.transfer = Some(Transfer {
                            sequence,
                            next_chunk: 0,
                            data,
                        });
                        AckStatus::Ok
                    }
                    Err(_) => AckStatus::NotFound,
                }
            }
            Command::MarkEvent { event, value } => shared.with(|s| {
                if !s.sampling {
                    return AckStatus::Rejected;
                }
                match s.log_meta(Meta::Event { event, value }) {
                    Logged::Ok => AckStatus::Ok,
                    _ => AckStatus::Busy,
                }
            }),
        }
    }
}

fn reconfigure<const N: usize>(s: &mut Shared<N>, key: u16, value: u32) -> AckStatus {
    let key = ConfigKey(key);
    let stopped = !s.sampling;
    let ok = match key {
        ConfigKey::COMPASS_PERIOD_MS => {
            let ok = stopped && (u32::from(MIN_COMPASS_PERIOD_MS)..=60_000).contains(&value);
            if ok {
                s.config.schedule.compass_period_ms = value as u16;
            }
            ok
        }
        ConfigKey::MAGNETOMETER => {
            let ok = stopped && value <= 1;
            if ok {
                s.config.schedule.magnetometer = value == 1;
            }
            ok
        }
        ConfigKey::NODE_ID => {
            let ok = stopped && value < u32::from(BROADCAST);
            if ok {
                s.config.node_id = value as u8;
            }
            ok
        }
        ConfigKey::HARDWARE_REVISION => {
            let ok = stopped && value <= u32::from(u16::MAX);
            if ok {
                s.config.hardware_revision = value as u16;
            }
            ok
        }
        ConfigKey::BEACON_LOG_DIVIDER => {
            let ok = (1..=u32::from(u16::MAX)).contains(&value);
            if ok {
                s.config.beacon_log_divider = value as u16;
            }
            ok
        }
        _ => false,
    };
    if !ok {
        return AckStatus::Rejected;
    }
    if s.sampling {
        s.log_config(key, value);
    }
    AckStatus::Ok
}
