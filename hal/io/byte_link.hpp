// ByteLink: the descriptor link's byte pipe to the robot's controller: a serial port (termios: raw,
// 8N1, the configured baud) on a tty or pty, a FIFO, or a regular file. Writes never block the loop:
// frames go into a bounded queue and leave it through non-blocking writes; a frame that does not fit
// the queue (a slow reader, or none) is dropped whole and counted. EIO, EPIPE or a hang-up close the
// port; it is reopened with a growing backoff, frames sent meanwhile are dropped and counted.
// A path under /dev (or named like a serial device, tty*) is never created: a missing device is an
// unplugged adapter, retried with the same backoff until it appears. Nothing here allocates after the
// constructor, whatever the link does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace roomsense::hal {

struct ByteLinkOptions {
    std::string path;
    int baud = 115200;               // serial ports only
    std::size_t queue_bytes = 8192;  // frames waiting for the reader
    int reopen_backoff_ms = 200;     // first retry; doubles up to 5 s
};

struct ByteLinkStats {
    std::uint64_t frames_sent = 0;     // written whole: their last byte left for the reader
    std::uint64_t frames_dropped = 0;  // did not fit the queue, the link was closed, or lost in the queue at a close
    std::uint64_t bytes_written = 0;
    std::uint64_t reopens = 0;       // opens that succeeded after a close or a failed first open
    std::uint64_t write_errors = 0;  // writes that closed the port (EIO, EPIPE, ENOSPC, a hang-up)
    std::uint64_t failed_opens = 0;  // open attempts that failed (no reader, device absent)
};

class ByteLink {
public:
    // Opens the path (a FIFO without a reader is retried later, not an error); throws
    // std::runtime_error naming the path when it cannot be a link (missing directory, a directory,
    // an unsupported baud rate). The queue is allocated here, once.
    explicit ByteLink(const ByteLinkOptions& options);
    ~ByteLink();
    ByteLink(const ByteLink&) = delete;
    ByteLink& operator=(const ByteLink&) = delete;

    // Queues one whole frame (or drops it) and writes what the reader takes now. Never blocks.
    bool send(const std::uint8_t* frame, std::size_t n, std::int64_t now_ns);
    // Writes what the reader takes now, reopens a closed port when its backoff has passed.
    void poll(std::int64_t now_ns);
    // At the end of a run: keeps writing for up to `timeout_ms` while the reader takes bytes.
    void drain(int timeout_ms);

    const ByteLinkStats& stats() const { return stats_; }
    // Frames queued and not yet written whole (neither sent nor dropped yet).
    std::size_t frames_in_queue() const { return ends_count_; }
    bool open() const { return fd_ >= 0; }
    // For people, at start-up: the path and what it is (allocates).
    std::string describe() const;

private:
    void try_open(std::int64_t now_ns);
    void close_port(std::int64_t now_ns);
    void flush(std::int64_t now_ns);
    void schedule_retry(std::int64_t now_ns);

    enum class Kind : std::uint8_t { file, fifo, character, device_absent };
    ByteLinkOptions options_;
    bool device_path_ = false;  // under /dev or named tty*: never created
    Kind kind_ = Kind::file;
    int fd_ = -1;
    bool serial_ = false;
    bool opened_once_ = false;
    bool closed_once_ = false;
    std::unique_ptr<std::uint8_t[]> queue_;
    std::size_t head_ = 0, size_ = 0;  // ring buffer
    // Where each queued frame ends, counted in bytes since the start (a ring of fixed capacity), and the
    // count of bytes that left the queue: a frame is sent when the count passes its end.
    static constexpr std::size_t kMaxQueuedFrames = 512;
    std::unique_ptr<std::uint64_t[]> ends_;
    std::size_t ends_head_ = 0, ends_count_ = 0;
    std::uint64_t queued_bytes_total_ = 0, left_bytes_total_ = 0;
    std::int64_t retry_at_ns_ = 0;
    int backoff_ms_ = 0;
    int open_errno_ = 0;
    ByteLinkStats stats_;
};

}  // namespace roomsense::hal
