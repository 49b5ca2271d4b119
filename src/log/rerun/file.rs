//! The `.rrd` file writer: rerun's encoder on a writer thread, with rerun's chunk manifest
//! (the file's footer) kept out of memory.
//!
//! rerun's own `FileSink` builds the footer in memory as the file is written: about 1 KiB
//! per chunk, and every episode logs one chunk per entity, so a long recording to one file
//! grew by some 55 KiB of resident memory per episode until the file closed. Here each
//! recording's manifest is built while its episode runs and, when the episode's recording
//! stream ends, encoded and appended to a spill file beside the `.rrd` (unlinked at once).
//! Closing the file copies the spill into the footer. The footer is the one rerun writes:
//! an `End` message whose payload is the protobuf `RrdFooter` (one `RrdManifest` per
//! recording; a repeated field, so the manifests' encodings concatenate) and the stream
//! footer pointing at it with its xxh32 checksum.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use ::rerun::external::re_log_encoding::{
    self as enc, Encodable as _, Encoder, MessageHeader, MessageKind, RrdManifestBuilder,
    StreamFooter, ToTransport as _,
};
use ::rerun::log::LogMsg;
use ::rerun::sink::{LogSink, SinkFlushError};
use ::rerun::StoreId;

type Failure = Box<dyn std::error::Error + Send + Sync>;

/// Messages queued for the writer thread (as rerun's `FileSink` does).
const QUEUE: usize = 1024;

enum Command {
    Send(LogMsg),
    /// These recordings have ended: their manifests go to the spill file.
    Seal(Vec<StoreId>),
    Flush(SyncSender<()>),
}

/// An `.rrd` file shared by the recordings of one or more recorders; the footer is written
/// when it is dropped.
pub(super) struct RrdFile {
    tx: Option<SyncSender<Command>>,
    thread: Option<JoinHandle<()>>,
    /// The first write error, if any; the writer stops at it.
    error: Arc<Mutex<Option<String>>>,
    path: PathBuf,
}

impl RrdFile {
    /// Creates (or truncates) the file at `path`; `footer` chooses whether it ends with
    /// rerun's chunk manifest.
    pub(super) fn create(path: &Path, footer: bool) -> std::io::Result<Self> {
        let writer = Writer::create(path, footer).map_err(std::io::Error::other)?;
        let (tx, rx) = sync_channel(QUEUE);
        let error = Arc::new(Mutex::new(None));
        let thread = std::thread::Builder::new()
            .name("rrd_writer".into())
            .spawn({
                let error = error.clone();
                move || writer.run(&rx, &error)
            })?;
        Ok(Self {
            tx: Some(tx),
            thread: Some(thread),
            error,
            path: path.to_path_buf(),
        })
    }

    fn command(&self, command: Command) {
        if let Some(tx) = &self.tx {
            // A stopped writer has kept its error; it is reported by `error`.
            let _ = tx.send(command);
        }
    }

    /// Marks these recordings as ended: no more messages of theirs follow.
    pub(super) fn seal(&self, stores: Vec<StoreId>) {
        if !stores.is_empty() {
            self.command(Command::Seal(stores));
        }
    }

    /// The first write error so far (without waiting for the queue).
    pub(super) fn error(&self) -> Option<String> {
        let error = self.error.lock().ok()?.clone()?;
        Some(format!("writing {}: {error}", self.path.display()))
    }
}

impl RrdFile {
    fn send(&self, msg: LogMsg) {
        self.command(Command::Send(msg));
    }

    /// Waits until the writer has written (and flushed) everything queued before.
    pub(super) fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let (done_tx, done_rx) = sync_channel(1);
        self.command(Command::Flush(done_tx));
        let waited = done_rx.recv_timeout(timeout);
        if let Some(message) = self.error() {
            return Err(SinkFlushError::Failed { message });
        }
        match waited {
            Ok(()) => Ok(()),
            Err(RecvTimeoutError::Timeout) => Err(SinkFlushError::Timeout),
            Err(RecvTimeoutError::Disconnected) => Err(SinkFlushError::Failed {
                message: format!("the writer of {} has stopped", self.path.display()),
            }),
        }
    }
}

impl Drop for RrdFile {
    fn drop(&mut self) {
        // Closing the queue ends the writer thread, which writes the footer.
        self.tx.take();
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        if let Some(error) = self.error() {
            eprintln!("rotorgym: {error}");
        }
    }
}

/// The state of the writer thread.
struct Writer {
    encoder: Encoder<BufWriter<File>>,
    compression: enc::Compression,
    footer: Option<Footer>,
}

/// The manifests: those of running recordings in memory, those of ended ones spilled.
struct Footer {
    building: HashMap<StoreId, RrdManifestBuilder>,
    spill: BufWriter<File>,
    spill_path: PathBuf,
    /// Bytes spilled so far, and their checksum.
    len: u64,
    crc: xxhash_rust::xxh32::Xxh32,
}

impl Writer {
    fn create(path: &Path, footer: bool) -> Result<Self, Failure> {
        let options = enc::EncodingOptions::PROTOBUF_COMPRESSED;
        let file = BufWriter::new(File::create(path)?);
        let mut encoder = Encoder::new_eager(enc::CrateVersion::LOCAL, options, file)?;
        // The footer is ours: the encoder keeps no manifest.
        encoder.do_not_emit_footer();
        let footer = if footer {
            Some(Footer::create(path)?)
        } else {
            None
        };
        Ok(Self {
            encoder,
            compression: options.compression,
            footer,
        })
    }

    fn run(mut self, rx: &Receiver<Command>, error: &Mutex<Option<String>>) {
        let failed = |e: Failure| {
            if let Ok(mut slot) = error.lock() {
                slot.get_or_insert(e.to_string());
            }
        };
        while let Ok(command) = rx.recv() {
            let (result, reply) = match command {
                Command::Send(msg) => (self.append(&msg), None),
                Command::Seal(stores) => (self.seal(&stores), None),
                Command::Flush(reply) => (
                    self.encoder.flush_blocking().map_err(Failure::from),
                    Some(reply),
                ),
            };
            let stop = result.map_err(failed).is_err();
            if let Some(reply) = reply {
                let _ = reply.send(());
            }
            if stop {
                return;
            }
        }
        if let Err(e) = self.finish() {
            failed(e);
        }
    }

    fn append(&mut self, msg: &LogMsg) -> Result<(), Failure> {
        let transport = msg.to_transport(self.compression)?;
        // SAFETY: the message is encoded with the encoder's own compression, as
        // `Encoder::append` does; this call returns where it went, for the manifest.
        let (span, uncompressed) =
            unsafe { self.encoder.append_transport_without_footer(&transport)? };
        if let (Some(footer), LogMsg::ArrowMsg(store, arrow)) = (&mut self.footer, msg) {
            let batch = re_sorbet::ChunkBatch::try_from(&arrow.batch)?;
            footer
                .building
                .entry(store.clone())
                .or_default()
                .append(&batch, span, uncompressed)?;
        }
        Ok(())
    }

    fn seal(&mut self, stores: &[StoreId]) -> Result<(), Failure> {
        match &mut self.footer {
            Some(footer) => stores.iter().try_for_each(|store| footer.seal(store)),
            None => Ok(()),
        }
    }

    /// Ends the stream: the footer (with every manifest, also of recordings never sealed)
    /// and a flush.
    fn finish(self) -> Result<(), Failure> {
        let Self {
            encoder, footer, ..
        } = self;
        let mut file = encoder.into_inner()?;
        if let Some(mut footer) = footer {
            let open: Vec<StoreId> = footer.building.keys().cloned().collect();
            open.iter().try_for_each(|store| footer.seal(store))?;
            footer.write_to(&mut file)?;
        }
        file.flush()?;
        Ok(())
    }
}

impl Footer {
    fn create(path: &Path) -> Result<Self, Failure> {
        static SPILLS: AtomicU64 = AtomicU64::new(0);
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let spill_path = path.with_file_name(format!(
            ".{name}.manifest-{}-{}",
            std::process::id(),
            SPILLS.fetch_add(1, Ordering::Relaxed)
        ));
        let spill = File::options()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&spill_path)?;
        // Unlinked now, so that nothing is left behind; the handle keeps it.
        #[cfg(unix)]
        std::fs::remove_file(&spill_path)?;
        Ok(Self {
            building: HashMap::new(),
            spill: BufWriter::new(spill),
            spill_path,
            len: 0,
            crc: xxhash_rust::xxh32::Xxh32::new(StreamFooter::CRC_SEED),
        })
    }

    /// Encodes the manifest of an ended recording onto the spill file.
    fn seal(&mut self, store: &StoreId) -> Result<(), Failure> {
        let Some(builder) = self.building.remove(store) else {
            return Ok(());
        };
        let footer = enc::RrdFooter {
            manifests: HashMap::from([(store.clone(), builder.build(store.clone())?)]),
        };
        let mut bytes = Vec::new();
        footer.to_transport(())?.to_rrd_bytes(&mut bytes)?;
        self.spill.write_all(&bytes)?;
        self.crc.update(&bytes);
        self.len += bytes.len() as u64;
        Ok(())
    }

    /// Writes the `End` message (the spilled manifests) and the stream footer to `file`.
    fn write_to(self, file: &mut BufWriter<File>) -> Result<(), Failure> {
        let mut spill = self.spill.into_inner().map_err(|e| e.into_error())?;
        spill.seek(SeekFrom::Start(0))?;
        let mut header = Vec::new();
        MessageHeader {
            kind: MessageKind::End,
            len: self.len,
        }
        .to_rrd_bytes(&mut header)?;
        file.write_all(&header)?;
        let start = file.stream_position()?;
        let copied = std::io::copy(&mut std::io::Read::take(&mut spill, self.len), file)?;
        if copied != self.len {
            return Err(format!("manifest spill short: {copied} of {} bytes", self.len).into());
        }
        let mut stream_footer = StreamFooter::from_rrd_footer_bytes(start, &[]);
        for entry in &mut stream_footer.entries {
            entry.rrd_footer_byte_span_from_start_excluding_header.len = self.len;
            entry.crc_excluding_header = self.crc.digest();
        }
        let mut tail = Vec::new();
        stream_footer.to_rrd_bytes(&mut tail)?;
        file.write_all(&tail)?;
        drop(spill);
        // (Already gone on Unix.)
        let _ = std::fs::remove_file(&self.spill_path);
        Ok(())
    }
}

/// One recording's sink: forwards to the shared file and, when its recording stream ends
/// (rerun drops a recording's sink after its last message), seals the recordings it saw.
pub(super) struct Forward {
    file: Arc<RrdFile>,
    stores: Mutex<Vec<StoreId>>,
}

impl Forward {
    pub(super) fn new(file: Arc<RrdFile>) -> Self {
        Self {
            file,
            stores: Mutex::new(Vec::new()),
        }
    }
}

impl LogSink for Forward {
    fn send(&self, msg: LogMsg) {
        if let Ok(mut stores) = self.stores.lock() {
            if !stores.contains(msg.store_id()) {
                stores.push(msg.store_id().clone());
            }
        }
        self.file.send(msg);
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        self.file.flush_blocking(timeout)
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

impl Drop for Forward {
    fn drop(&mut self) {
        let stores = std::mem::take(self.stores.get_mut().unwrap_or_else(|e| e.into_inner()));
        self.file.seal(stores);
    }
}
