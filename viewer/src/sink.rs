//! The threaded sink. The file and the viewer each get a thread and a recording
//! stream of their own, fed by channels: the file's channel never drops a row (the run
//! waits when it is full) and is joined at the end (so the footer is written); the viewer's is bounded and never
//! waited on for long, so a viewer that is missing, slow or gone can neither stall the
//! run nor cost the file a row.

use crate::blueprint::Feed;
use crate::painter::Painter;
use crate::scene::Scene;
use crate::{listening, viewer_address, RerunTarget, APP_ID, RECORDING_FILE};
use anyhow::Context;
use rerun::RecordingStream;
use run::{Columns, Resumed, Row, Sink, SinkContext, SinkEntry};
use scenario::Scenario;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// A row as sent to a recording thread: its index, the row (shared by both threads) and
/// the wall time since the sink was made [s], for the real-time factor.
pub(crate) type Sent = (u64, Arc<Row>, f64);

/// Rows the file's channel holds before the run waits for the file: a run faster than
/// rerun's encoding (in process) would otherwise queue its rows without bound.
const FILE_QUEUE: usize = 1024;
/// Rows waiting for the live viewer beyond which the oldest are dropped (a viewer that
/// stopped reading): a few minutes of rows at 20 rows/s.
const LIVE_QUEUE: usize = 16_384;
/// How long the end of a run waits for the viewer to take the last rows.
const LIVE_FLUSH: Duration = Duration::from_secs(2);
/// How long the end of a run waits for the viewer's stream to close, once flushed.
const LIVE_CLOSE: Duration = Duration::from_secs(1);

/// The rows the live viewer has not drawn yet, oldest first, shared by the run (which
/// adds and never waits) and the viewer's thread (which takes them all at each frame).
#[derive(Default)]
struct Pending {
    rows: VecDeque<Sent>,
    /// The run has ended: draw what is left, then stop.
    closed: bool,
    /// Rows dropped because the viewer's thread did not take them (a stalled viewer).
    dropped: u64,
}

/// The mailbox between the run and the viewer's thread.
#[derive(Default)]
pub(crate) struct Mailbox {
    pending: Mutex<Pending>,
    ready: Condvar,
}

impl Mailbox {
    /// Add a row; the oldest goes when [`LIVE_QUEUE`] are waiting.
    fn post(&self, sent: Sent) {
        let mut p = self.pending.lock().unwrap_or_else(|e| e.into_inner());
        if p.rows.len() >= LIVE_QUEUE {
            p.rows.pop_front();
            p.dropped += 1;
        }
        p.rows.push_back(sent);
        drop(p);
        self.ready.notify_one();
    }

    /// Every row waiting, once there is one (or `None` once closed and empty); waits at
    /// most `patience`, then gives an empty batch.
    fn take(&self, patience: Duration) -> Option<Vec<Sent>> {
        let mut p = self.pending.lock().unwrap_or_else(|e| e.into_inner());
        if p.rows.is_empty() && !p.closed {
            p = self
                .ready
                .wait_timeout(p, patience)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        if p.rows.is_empty() && p.closed {
            return None;
        }
        Some(p.rows.drain(..).collect())
    }

    /// The simulated time of the newest row waiting, if any: how far the run is ahead of
    /// the frame being drawn.
    pub(crate) fn newest(&self) -> Option<f64> {
        let p = self.pending.lock().unwrap_or_else(|e| e.into_inner());
        p.rows.back().map(|(_, row, _)| row.t())
    }

    fn close(&self) -> u64 {
        let mut p = self.pending.lock().unwrap_or_else(|e| e.into_inner());
        p.closed = true;
        let dropped = p.dropped;
        drop(p);
        self.ready.notify_all();
        dropped
    }
}

/// The viewer's recorder: fed without waiting, drawing at most [`FRAME_RATE`] frames a
/// second, abandoned if it stalls.
struct Live {
    mailbox: Arc<Mailbox>,
    done: Receiver<()>,
    handle: Option<JoinHandle<()>>,
}

/// Frames a second sent to a live viewer: each draws the newest row's scene and adds
/// every row since the last frame to the plots, so that a viewer that draws slower than
/// the run shows the present rather than falling behind. Measured on two cores with the
/// viewer's software renderer beside a paced distributed run: at 10 frames a second the
/// viewer took in about 3 (it showed t = 11.45 s when the run was near 39 s); at 4 it kept within 2 s
/// (docs/viewer.md, "a live view that keeps up").
pub const FRAME_RATE: f64 = 4.0;

/// The rerun sink: `recording.rrd` always, a live viewer on request.
pub struct RerunSink {
    file: Option<SyncSender<Sent>>,
    file_thread: Option<JoinHandle<anyhow::Result<()>>>,
    live: Option<Live>,
    path: PathBuf,
    rows: u64,
    began: std::time::Instant,
}

impl RerunSink {
    /// The sink for a target, or `None` for [`RerunTarget::Off`]. The file is created
    /// here; a viewer that cannot be reached is reported on stderr and the run goes on.
    pub fn new(
        target: &RerunTarget,
        scenario: &Scenario,
        columns: &Columns,
        run_dir: &Path,
    ) -> anyhow::Result<Option<RerunSink>> {
        Self::continuing(target, scenario, columns, run_dir, 0)
    }

    /// The sink of a run continued from its row `rows`: the same recording (its id is
    /// the run folder's) in the next file of its own, so that the viewer opens them all
    /// as one.
    pub fn continuing(
        target: &RerunTarget,
        scenario: &Scenario,
        columns: &Columns,
        run_dir: &Path,
        rows: u64,
    ) -> anyhow::Result<Option<RerunSink>> {
        let (path, viewer) = match target {
            RerunTarget::Off => return Ok(None),
            RerunTarget::File => (run_dir.join(RECORDING_FILE), None),
            RerunTarget::Spawn => (run_dir.join(RECORDING_FILE), Some(None)),
            RerunTarget::Connect(url) => {
                viewer_address(url)?;
                (run_dir.join(RECORDING_FILE), Some(Some(url.clone())))
            }
            RerunTarget::Save(p) => (p.clone(), None),
        };
        let scene = Arc::new(Scene::new(scenario, columns));
        let recording = recording_id(scenario, run_dir);
        let path = file_path(&path, rows > 0);
        let rec = save(scenario, &recording, &path)?;
        let (tx, rx) = mpsc::sync_channel::<Sent>(FILE_QUEUE);
        let painter = Painter::new(Arc::clone(&scene), Feed::File);
        let file_thread = std::thread::Builder::new()
            .name("rerun-file".into())
            .spawn(move || record_file(rec, painter, rx))?;
        let live = viewer.map(|url| spawn_live(url, scenario, recording, scene));
        Ok(Some(RerunSink {
            file: Some(tx),
            file_thread: Some(file_thread),
            live: live.transpose()?,
            path,
            rows,
            began: std::time::Instant::now(),
        }))
    }

    /// Its registration with a run, unless the target is [`RerunTarget::Off`]: a fresh
    /// recording, or a continued run's in the next file of its own.
    pub fn entry(target: RerunTarget) -> Option<SinkEntry> {
        (target != RerunTarget::Off).then(|| {
            SinkEntry::new(
                "recording",
                move |ctx: &SinkContext, resumed: Option<Resumed>| {
                    let rows = resumed.map_or(0, |r| r.rows);
                    let sink =
                        RerunSink::continuing(&target, ctx.scenario, ctx.columns, ctx.dir, rows)?;
                    Ok(sink.map(|s| Box::new(s) as Box<dyn Sink>))
                },
            )
        })
    }

    /// The recording file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Waits for the file (its footer written) and, briefly, for the viewer.
    fn close(&mut self) -> anyhow::Result<()> {
        drop(self.file.take());
        if let Some(mut live) = self.live.take() {
            let dropped = live.mailbox.close();
            match live.done.recv_timeout(LIVE_FLUSH + Duration::from_secs(1)) {
                Err(mpsc::RecvTimeoutError::Timeout) => eprintln!(
                    "rerun: the viewer has not taken the last rows in time; left behind ({} has all)",
                    self.path.display()
                ),
                _ => {
                    // Flushed: give its stream a moment to close the connection cleanly.
                    let began = std::time::Instant::now();
                    while live.handle.as_ref().is_some_and(|h| !h.is_finished())
                        && began.elapsed() < LIVE_CLOSE
                    {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    if let Some(h) = live.handle.take().filter(|h| h.is_finished()) {
                        let _ = h.join();
                    }
                }
            }
            if dropped > 0 {
                eprintln!(
                    "rerun: the viewer stopped taking rows and missed {dropped} ({} has all)",
                    self.path.display()
                );
            }
        }
        match self.file_thread.take() {
            Some(h) => h
                .join()
                .map_err(|_| anyhow::anyhow!("the rerun file thread panicked"))?
                .with_context(|| format!("writing {}", self.path.display())),
            None => Ok(()),
        }
    }
}

/// Same application and recording id for the file and the viewer: one recording.
fn builder(name: &str, recording: &str) -> anyhow::Result<rerun::RecordingStreamBuilder> {
    Ok(
        rerun::RecordingStreamBuilder::new(rerun::ApplicationId::try_new(APP_ID)?)
            .recording_id(recording)
            .recording_name(name)
            .send_properties(true)
            .enabled(true),
    )
}

/// Rows up to which a recording file gets its footer (its chunk index). rerun's file sink
/// keeps an index entry per chunk in memory until it writes the footer at the end (about
/// 1 KB per row here), so a longer run's file is written without it and the run stays in
/// bounded memory: the file is a complete recording that the viewer reads, though `rerun
/// rrd verify` misses the footer and `rerun rrd optimize` adds it.
pub const INDEXED_ROWS: f64 = 20_000.0;

/// The file of a recording: `recording.rrd`, or for a resumed run the next free one of
/// `recording.1.rrd`, `recording.2.rrd`, …, all with the run's recording id, so that
/// `rerun RUN_DIR/recording*.rrd` shows the whole run.
fn file_path(first: &Path, resumed: bool) -> PathBuf {
    let path = |k: u32| match k {
        0 => first.to_path_buf(),
        k => first.with_extension(format!("{k}.rrd")),
    };
    let mut k = 0;
    while resumed && std::fs::symlink_metadata(path(k)).is_ok() {
        k += 1;
    }
    path(k)
}

/// The file's recording stream, with its footer if the run is short enough.
fn save(scenario: &Scenario, recording: &str, path: &Path) -> anyhow::Result<RecordingStream> {
    let indexed = scenario.schedule.rows() <= INDEXED_ROWS;
    let sink = rerun::sink::FileSink::with_options(
        path,
        rerun::sink::FileSinkOptions {
            write_footer: indexed,
        },
    )
    .with_context(|| format!("creating {}", path.display()))?;
    if !indexed {
        eprintln!(
            "rerun: {} is written without its footer (chunk index) to keep memory bounded \
             over {} rows; `rerun rrd optimize` adds it",
            path.display(),
            scenario.schedule.rows()
        );
    }
    Ok(builder(&scenario.name, recording)?.set_sinks((sink,))?)
}

/// The run folder's name, which is unique per run, or the scenario's name.
fn recording_id(scenario: &Scenario, run_dir: &Path) -> String {
    run_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| scenario.name.clone())
}

/// The file's thread: every row, in order, then the stream is dropped (footer).
fn record_file(
    rec: RecordingStream,
    mut painter: Painter,
    rx: Receiver<Sent>,
) -> anyhow::Result<()> {
    painter.setup(&rec)?;
    let mut batch = Vec::with_capacity(crate::painter::SERIES_BATCH);
    for sent in rx {
        painter.row(&rec, sent, &mut batch)?;
    }
    painter.flush(&rec, &mut batch)?;
    rec.flush_blocking()?;
    drop(rec);
    Ok(())
}

/// Start the viewer's thread: it spawns or checks the viewer, then streams what it is fed.
fn spawn_live(
    url: Option<String>,
    scenario: &Scenario,
    recording: String,
    scene: Arc<Scene>,
) -> anyhow::Result<Live> {
    let mailbox = Arc::new(Mailbox::default());
    let (done_tx, done) = mpsc::channel();
    let builder = builder(&scenario.name, &recording)?;
    let inbox = Arc::clone(&mailbox);
    let handle = std::thread::Builder::new()
        .name("rerun-viewer".into())
        .spawn(move || {
            let Some(rec) = connect(url, builder) else {
                // Nobody to draw for: let the run's rows go.
                while inbox.take(Duration::from_secs(1)).is_some() {}
                return;
            };
            let result = draw_live(&rec, Painter::new(scene, Feed::Live), &inbox);
            if let Err(e) = result {
                eprintln!("rerun: streaming to the viewer stopped: {e:#}");
                while inbox.take(Duration::from_secs(1)).is_some() {}
            }
            let _ = rec.flush_with_timeout(LIVE_FLUSH);
            let _ = done_tx.send(());
            // Dropping may block on a viewer that stopped reading; nobody waits for it.
            drop(rec);
        })?;
    Ok(Live {
        mailbox,
        done,
        handle: Some(handle),
    })
}

/// The viewer's frames: at most [`FRAME_RATE`] a second, each of every row waiting.
fn draw_live(rec: &RecordingStream, mut painter: Painter, inbox: &Mailbox) -> anyhow::Result<()> {
    painter.setup(rec)?;
    let frame = Duration::from_secs_f64(1.0 / FRAME_RATE);
    let mut due = std::time::Instant::now();
    while let Some(rows) = inbox.take(Duration::from_secs(1)) {
        if rows.is_empty() {
            continue;
        }
        painter.frame(rec, &rows, inbox)?;
        // A frame's chunks leave together, so that the viewer seldom draws a frame half
        // taken in (a unit posed at the new time beside one at the last).
        let _ = rec.flush_with_timeout(frame);
        due += frame;
        let now = std::time::Instant::now();
        match due.checked_duration_since(now) {
            Some(wait) => std::thread::sleep(wait),
            None => due = now,
        }
    }
    Ok(())
}

/// A stream to the viewer if one is listening (spawned first for `None`).
fn connect(url: Option<String>, builder: rerun::RecordingStreamBuilder) -> Option<RecordingStream> {
    let url = match url {
        Some(url) => url,
        None => match rerun::spawn(&rerun::SpawnOptions {
            wait_for_bind: true,
            ..Default::default()
        }) {
            Ok(info) => format!("rerun+http://127.0.0.1:{}/proxy", info.port),
            Err(e) => {
                eprintln!("rerun: could not start a viewer ({e}); recording to the file only");
                return None;
            }
        },
    };
    if !listening(&url) {
        eprintln!("rerun: no viewer listening at {url}; recording to the file only");
        return None;
    }
    match builder.connect_grpc_opts(url.clone()) {
        Ok(rec) => Some(rec),
        Err(e) => {
            eprintln!("rerun: cannot stream to {url} ({e}); recording to the file only");
            None
        }
    }
}

impl Sink for RerunSink {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let step = self.rows;
        let row = Arc::new(row.clone());
        let wall = self.began.elapsed().as_secs_f64();
        self.rows += 1;
        if let Some(live) = &self.live {
            live.mailbox.post((step, Arc::clone(&row), wall));
        }
        let sent = self
            .file
            .as_ref()
            .is_some_and(|tx| tx.send((step, row, wall)).is_ok());
        if !sent {
            // The file's thread has ended: report why.
            self.close()?;
            anyhow::bail!("{} is closed", self.path.display());
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.close()
    }

    /// Back to row `rows` (a restart): the rows after it are logged again, at the same
    /// times, with the same values.
    fn rewind(&mut self, _part: &[u8], rows: u64) -> anyhow::Result<()> {
        self.rows = rows;
        Ok(())
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        let _ = self.close();
    }
}
