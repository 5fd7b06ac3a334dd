#include "tests/support/fake_v4l2.hpp"

#include "app/heap_counter.hpp"

#include <fcntl.h>
#include <linux/version.h>
#include <sys/mman.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace roomsense::testing {

namespace {

constexpr int kFirstFd = 1000;  // far from the process's real fds: a fake fd given to the kernel fails
constexpr std::size_t kPageBytes = 4096;
constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kForever = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kFar = kForever / 4;  // stall ends from here on count as never (no overflow in slot maths)
constexpr std::uint32_t kCapture = V4L2_BUF_TYPE_VIDEO_CAPTURE;

int fail(int error) {
    errno = error;
    return -1;
}

// Copies a NUL-terminated text into a fixed V4L2 name field, cut to fit and zero-padded.
void copy_text(std::uint8_t* to, std::size_t size, const char* from) {
    std::memset(to, 0, size);
    std::memcpy(to, from, std::min(std::strlen(from), size - 1));
}

struct Fraction {
    std::uint32_t numerator = 1, denominator = 30;
};

// The frame interval of a rate as a small exact fraction: 30 Hz -> 1/30, 7.5 Hz -> 2/15, 29.97 -> 100/2997.
Fraction interval_of(double rate_hz) {
    for (std::uint32_t n = 1; n <= 1000; ++n) {
        const double d = rate_hz * n;
        if (std::abs(d - std::round(d)) < 1e-6) {
            const auto den = static_cast<std::uint32_t>(std::lround(d));
            const std::uint32_t g = std::gcd(n, den);
            return {n / g, den / g};
        }
    }
    return {1000, static_cast<std::uint32_t>(std::lround(rate_hz * 1000))};
}

std::int64_t period_of(Fraction f) {
    return std::llround(1e9 * static_cast<double>(f.numerator) / static_cast<double>(f.denominator));
}

bool known_fourcc(std::uint32_t fourcc) {
    return fourcc == V4L2_PIX_FMT_GREY || fourcc == V4L2_PIX_FMT_YUYV || fourcc == V4L2_PIX_FMT_MJPEG;
}

const char* description_of(std::uint32_t fourcc) {  // the kernel's own names (v4l_fill_fmtdesc)
    switch (fourcc) {
        case V4L2_PIX_FMT_GREY: return "8-bit Greyscale";
        case V4L2_PIX_FMT_YUYV: return "YUYV 4:2:2";
        default: return "Motion-JPEG";
    }
}

// Compressed formats have no line pitch: the spec has bytesperline 0 for them.
std::uint32_t bytes_per_line(std::uint32_t fourcc, cv::Size size) {
    const auto width = static_cast<std::uint32_t>(size.width);
    switch (fourcc) {
        case V4L2_PIX_FMT_GREY: return width;
        case V4L2_PIX_FMT_YUYV: return 2 * width;
        default: return 0;
    }
}

// MJPEG: a bound no JPEG of the image reaches in practice (a bigger one is cut and flagged as an error).
std::uint32_t size_image(std::uint32_t fourcc, cv::Size size) {
    const auto pixels = static_cast<std::uint32_t>(size.width) * static_cast<std::uint32_t>(size.height);
    switch (fourcc) {
        case V4L2_PIX_FMT_GREY: return pixels;
        case V4L2_PIX_FMT_YUYV: return 2 * pixels;
        default: return 3 * pixels + 4096;
    }
}

// The bytes every frame of a stream carries, in the negotiated format.
std::vector<std::uint8_t> render_frame(const cv::Mat& image, std::uint32_t fourcc, cv::Size size) {
    cv::Mat sized;
    if (image.size() == size) {
        sized = image;
    } else {
        cv::resize(image, sized, size, 0, 0, cv::INTER_AREA);
    }
    std::vector<std::uint8_t> out;
    if (fourcc == V4L2_PIX_FMT_MJPEG) {
        cv::imencode(".jpg", sized, out);
        return out;
    }
    const auto w = static_cast<std::size_t>(size.width);
    const auto h = static_cast<std::size_t>(size.height);
    if (fourcc == V4L2_PIX_FMT_GREY) {
        cv::Mat grey;
        if (sized.channels() == 3) {
            cv::cvtColor(sized, grey, cv::COLOR_BGR2GRAY);
        } else {
            grey = sized;
        }
        out.resize(w * h);
        for (std::size_t y = 0; y < h; ++y) std::memcpy(out.data() + y * w, grey.ptr(static_cast<int>(y)), w);
        return out;
    }
    // YUYV: Y0 U Y1 V per pixel pair, U and V the pair's mean.
    out.resize(2 * w * h);
    if (sized.channels() == 1) {
        for (std::size_t y = 0; y < h; ++y) {
            const std::uint8_t* row = sized.ptr(static_cast<int>(y));
            std::uint8_t* to = out.data() + 2 * w * y;
            for (std::size_t x = 0; x < w; ++x) {
                to[2 * x] = row[x];
                to[2 * x + 1] = 128;
            }
        }
        return out;
    }
    cv::Mat yuv;
    cv::cvtColor(sized, yuv, cv::COLOR_BGR2YUV);
    for (std::size_t y = 0; y < h; ++y) {
        const auto* row = yuv.ptr<cv::Vec3b>(static_cast<int>(y));
        std::uint8_t* to = out.data() + 2 * w * y;
        for (std::size_t x = 0; x + 1 < w; x += 2) {
            const cv::Vec3b& a = row[x];
            const cv::Vec3b& b = row[x + 1];
            to[2 * x] = a[0];
            to[2 * x + 1] = static_cast<std::uint8_t>((a[1] + b[1] + 1) / 2);
            to[2 * x + 2] = b[0];
            to[2 * x + 3] = static_cast<std::uint8_t>((a[2] + b[2] + 1) / 2);
        }
    }
    return out;
}

timeval to_timeval(std::int64_t t_ns) {
    std::int64_t sec = t_ns / kNsPerS;
    std::int64_t rest = t_ns % kNsPerS;
    if (rest < 0) {  // floor, so a negative time still has 0 <= tv_usec < 1e6
        --sec;
        rest += kNsPerS;
    }
    timeval tv{};
    tv.tv_sec = static_cast<decltype(tv.tv_sec)>(sec);
    tv.tv_usec = static_cast<decltype(tv.tv_usec)>(rest / 1000);
    return tv;
}

// The four controls, in id order (QUERYCTRL's NEXT_CTRL walks them so). Names are the kernel's.
struct ControlInfo {
    std::uint32_t id;
    std::uint32_t type;
    const char* name;
    std::int32_t minimum, maximum, step, default_value;
};
constexpr std::array<ControlInfo, 4> kControls{{
    {V4L2_CID_AUTOGAIN, V4L2_CTRL_TYPE_BOOLEAN, "Gain, Automatic", 0, 1, 1, 1},
    {V4L2_CID_GAIN, V4L2_CTRL_TYPE_INTEGER, "Gain", 0, 255, 1, 32},
    {V4L2_CID_EXPOSURE_AUTO, V4L2_CTRL_TYPE_MENU, "Auto Exposure", V4L2_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, 1,
     V4L2_EXPOSURE_AUTO},
    {V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CTRL_TYPE_INTEGER, "Exposure Time, Absolute", 1, 10000, 1, 100},
}};
constexpr std::size_t kAutogain = 0, kGain = 1, kExposureAuto = 2, kExposureAbsolute = 3;
constexpr std::array<const char*, 2> kExposureMenu{"Auto Mode", "Manual Mode"};

int control_index(std::uint32_t id) {
    for (std::size_t i = 0; i < kControls.size(); ++i)
        if (kControls[i].id == id) return static_cast<int>(i);
    return -1;
}

bool control_present(const FakeNodeSpec& spec, std::size_t i) {
    return i <= kGain ? spec.has_gain_controls : spec.has_exposure_controls;
}

// As an auto cluster in the kernel's control framework: the manual control is inactive while auto is on.
bool control_inactive(const std::array<std::int32_t, 4>& values, std::size_t i) {
    if (i == kGain) return values[kAutogain] != 0;
    if (i == kExposureAbsolute) return values[kExposureAuto] != static_cast<std::int32_t>(V4L2_EXPOSURE_MANUAL);
    return false;
}

std::size_t nearest_size(const FakeFormat& format, std::uint32_t width, std::uint32_t height) {
    // The kernel's v4l2_find_nearest_size measure: |dw| + |dh|, the first of equals.
    std::size_t best = 0;
    std::int64_t best_error = kForever;
    for (std::size_t i = 0; i < format.sizes.size(); ++i) {
        const std::int64_t error = std::abs(std::int64_t{format.sizes[i].width} - std::int64_t{width}) +
                                   std::abs(std::int64_t{format.sizes[i].height} - std::int64_t{height});
        if (error < best_error) {
            best = i;
            best_error = error;
        }
    }
    return best;
}

std::size_t nearest_rate(const FakeFormat& format, double rate_hz) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < format.rates_hz.size(); ++i)
        if (std::abs(format.rates_hz[i] - rate_hz) < std::abs(format.rates_hz[best] - rate_hz)) best = i;
    return best;
}

// Frame k of a stream comes at base_ns + (k + 1) * period_ns.
std::int64_t slot_ns(std::int64_t base_ns, std::int64_t period_ns, std::int64_t k) {
    return base_ns + (k + 1) * period_ns;
}

}  // namespace

namespace fake_v4l2_detail {

// A fixed ring of buffer indices (sized at REQBUFS; a buffer is in at most one ring, so it never overflows).
struct IndexRing {
    std::vector<std::uint32_t> slots;
    std::size_t head = 0, size = 0;
    void reset(std::size_t capacity) {
        slots.assign(capacity, 0);
        head = size = 0;
    }
    void clear() { head = size = 0; }
    void push(std::uint32_t index) {
        slots[(head + size) % slots.size()] = index;
        ++size;
    }
    std::uint32_t pop() {
        const std::uint32_t index = slots[head];
        head = (head + 1) % slots.size();
        --size;
        return index;
    }
};

enum class BufferState { dequeued, queued, done };

struct BufferSlot {
    BufferState state = BufferState::dequeued;
    std::uint32_t bytesused = 0, sequence = 0;
    bool error = false;
    timeval timestamp{};
    int maps = 0;
};

// The buffers of one REQBUFS; shared with the mappings, so memory outlives close and unplug until munmap.
struct BufferPool {
    std::unique_ptr<std::uint8_t[]> memory;
    std::size_t length = 0, stride = 0;  // stride: length rounded up to a page (the mmap offsets)
    std::vector<BufferSlot> slots;
};

// One device state: what a driver keeps between opens until the device goes (a replug makes a fresh one).
struct Device {
    explicit Device(const FakeNodeSpec& spec) : size(spec.formats[0].sizes[0]) {
        for (std::size_t i = 0; i < kControls.size(); ++i) controls[i] = kControls[i].default_value;
    }
    bool dead = false;
    std::size_t format = 0;  // into spec.formats
    cv::Size size;
    std::size_t rate = 0;  // into the format's rates_hz
    std::array<std::int32_t, 4> controls{};
    std::shared_ptr<BufferPool> pool;  // null until REQBUFS
    int owner_fd = -1;                 // the fd that allocated the buffers (videobuf2's queue owner)
    bool streaming = false;
    bool waiting_for_buffers = true;  // no QBUF since REQBUFS/STREAMOFF: poll reports POLLERR
    std::int64_t base_ns = 0, period_ns = 0;
    std::int64_t next_slot = 0;  // the next frame slot k of the stream
    std::uint32_t sequence = 0;  // the next V4L2 sequence number
    IndexRing queued, done;
    std::vector<std::uint8_t> frame;  // the stream's frame bytes, rendered at STREAMON
};

struct PlugEvent {
    std::int64_t at_ns;
    bool plugged;
    bool fired = false;
};

// Sequences [first, end) not fired yet from `next` on: each fires once.
struct SequenceRange {
    std::uint64_t first, end, next;
};

struct Window {
    std::int64_t from_ns, until_ns;
};

struct Node {
    FakeNodeSpec spec;
    std::vector<std::vector<Fraction>> intervals;  // per format, per rate
    bool present = true;
    int opens = 0;
    std::shared_ptr<Device> device;  // the latest device state
    std::vector<PlugEvent> plug_events;
    std::vector<SequenceRange> drops, errors;
    std::vector<Window> stalls;
};

struct FdEntry {
    std::shared_ptr<Device> device;
    Node* node;
    bool open;
    bool nonblocking;
};

struct Mapping {
    std::uint8_t* address;
    std::size_t length;
    std::shared_ptr<BufferPool> pool;
    std::uint32_t index;
};

namespace {

bool fire(std::vector<SequenceRange>& ranges, std::uint32_t sequence) {
    bool fired = false;
    for (SequenceRange& r : ranges) {
        if (sequence >= r.next && sequence < r.end) {
            r.next = std::uint64_t{sequence} + 1;
            fired = true;
        }
    }
    return fired;
}

// The first slot at or after k that no stall swallows, or -1 when a stall lasts for ever.
std::int64_t productive_slot(const Node& node, const Device& d, std::int64_t k) {
    for (bool moved = true; moved;) {
        moved = false;
        const std::int64_t t = slot_ns(d.base_ns, d.period_ns, k);
        for (const Window& w : node.stalls) {
            if (t < w.from_ns || t >= w.until_ns) continue;
            if (w.until_ns >= kFar) return -1;
            // The first k with base + (k + 1) * period >= until.
            const std::int64_t span = w.until_ns - d.base_ns;
            k = std::max(k + 1, (span + d.period_ns - 1) / d.period_ns - 1);
            moved = true;
            break;
        }
    }
    return k;
}

void fill_buffer(v4l2_buffer& b, const BufferPool& pool, std::uint32_t index) {
    const BufferSlot& s = pool.slots[index];
    std::memset(&b, 0, sizeof b);
    b.index = index;
    b.type = kCapture;
    b.memory = V4L2_MEMORY_MMAP;
    b.m.offset = static_cast<std::uint32_t>(index * pool.stride);
    b.length = static_cast<std::uint32_t>(pool.length);
    b.bytesused = s.bytesused;
    b.field = V4L2_FIELD_NONE;
    b.timestamp = s.timestamp;
    b.sequence = s.sequence;
    b.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    if (s.maps > 0) b.flags |= V4L2_BUF_FLAG_MAPPED;
    if (s.state == BufferState::queued) b.flags |= V4L2_BUF_FLAG_QUEUED;
    if (s.state == BufferState::done) b.flags |= V4L2_BUF_FLAG_DONE | (s.error ? V4L2_BUF_FLAG_ERROR : 0u);
}

void fill_pix(v4l2_pix_format& pix, std::uint32_t fourcc, cv::Size size) {
    std::memset(&pix, 0, sizeof pix);
    pix.width = static_cast<std::uint32_t>(size.width);
    pix.height = static_cast<std::uint32_t>(size.height);
    pix.pixelformat = fourcc;
    pix.field = V4L2_FIELD_NONE;
    pix.bytesperline = bytes_per_line(fourcc, size);
    pix.sizeimage = size_image(fourcc, size);
    pix.colorspace = V4L2_COLORSPACE_SRGB;
    pix.priv = V4L2_PIX_FMT_PRIV_MAGIC;  // as the V4L2 core sets it: the extended fields are valid
}

// Every buffer back to the dequeued state (STREAMOFF, close, REQBUFS 0).
void cancel_queues(Device& d) {
    if (d.pool)
        for (BufferSlot& s : d.pool->slots) s.state = BufferState::dequeued;
    d.queued.clear();
    d.done.clear();
}

}  // namespace
}  // namespace fake_v4l2_detail

using fake_v4l2_detail::BufferPool;
using fake_v4l2_detail::BufferSlot;
using fake_v4l2_detail::BufferState;

FakeV4l2::FakeV4l2(std::int64_t start_ns) : now_ns_(start_ns) {}
FakeV4l2::~FakeV4l2() = default;

void FakeV4l2::add_node(FakeNodeSpec spec) {
    const auto refuse = [&](const char* why) {
        throw std::invalid_argument("FakeV4l2::add_node(" + spec.path + "): " + why);
    };
    if (spec.path.empty()) refuse("no path");
    for (const auto& n : nodes_)
        if (n->spec.path == spec.path) refuse("path already added");
    if (spec.formats.empty()) refuse("no formats");
    for (const FakeFormat& f : spec.formats) {
        if (!known_fourcc(f.fourcc)) refuse("fourcc not GREY, YUYV or MJPEG");
        if (std::count_if(spec.formats.begin(), spec.formats.end(),
                          [&](const FakeFormat& g) { return g.fourcc == f.fourcc; }) > 1)
            refuse("a fourcc listed twice");
        if (f.sizes.empty() || f.rates_hz.empty()) refuse("a format without sizes or rates");
        for (const cv::Size& s : f.sizes) {
            if (s.width <= 0 || s.height <= 0) refuse("an empty size");
            if (f.fourcc == V4L2_PIX_FMT_YUYV && s.width % 2 != 0) refuse("an odd YUYV width");
        }
        for (double r : f.rates_hz)
            if (!(r > 0)) refuse("a rate not above 0");
    }
    if (spec.image.empty() || (spec.image.type() != CV_8UC1 && spec.image.type() != CV_8UC3))
        refuse("image not CV_8UC1 or CV_8UC3");
    if (spec.max_buffers < 2) refuse("max_buffers below 2");
    auto node = std::make_unique<Node>();
    for (const FakeFormat& f : spec.formats) {
        std::vector<Fraction> intervals;
        for (double r : f.rates_hz) intervals.push_back(interval_of(r));
        node->intervals.push_back(std::move(intervals));
    }
    node->spec = std::move(spec);
    node->device = std::make_shared<Device>(node->spec);
    nodes_.push_back(std::move(node));
}

FakeV4l2::Node& FakeV4l2::node_at(const std::string& path) {
    return const_cast<Node&>(static_cast<const FakeV4l2&>(*this).node_at(path));
}

const FakeV4l2::Node& FakeV4l2::node_at(const std::string& path) const {
    for (const auto& n : nodes_)
        if (n->spec.path == path) return *n;
    throw std::invalid_argument("FakeV4l2: no node " + path);
}

FakeV4l2::FdEntry* FakeV4l2::entry(int fd) {
    return const_cast<FdEntry*>(static_cast<const FakeV4l2&>(*this).entry(fd));
}

const FakeV4l2::FdEntry* FakeV4l2::entry(int fd) const {
    if (fd < kFirstFd) return nullptr;
    const auto i = static_cast<std::size_t>(fd - kFirstFd);
    if (i >= fds_.size() || !fds_[i].open) return nullptr;
    return &fds_[i];
}

// Scripted events.

void FakeV4l2::drop_sequences(const std::string& path, std::uint32_t first, std::uint32_t count) {
    if (count > 0) node_at(path).drops.push_back({first, std::uint64_t{first} + count, first});
}

void FakeV4l2::flag_error(const std::string& path, std::uint32_t sequence) {
    node_at(path).errors.push_back({sequence, std::uint64_t{sequence} + 1, sequence});
}

void FakeV4l2::unplug(const std::string& path, std::int64_t at_ns) {
    Node& node = node_at(path);
    node.plug_events.push_back({at_ns, false});
    catch_up(node, now_ns_);  // an event time already past takes effect now
}

void FakeV4l2::replug(const std::string& path, std::int64_t at_ns) {
    Node& node = node_at(path);
    node.plug_events.push_back({at_ns, true});
    catch_up(node, now_ns_);
}

void FakeV4l2::stall(const std::string& path, std::int64_t from_ns, std::int64_t until_ns) {
    if (until_ns > from_ns) node_at(path).stalls.push_back({from_ns, until_ns});
}

void FakeV4l2::set_timestamp_offset(const std::string& path, std::int64_t offset_ns) {
    node_at(path).spec.timestamp_offset_ns = offset_ns;
}

// Introspection.

std::int64_t FakeV4l2::now() const { return now_ns_; }

int FakeV4l2::open_fds() const {
    return static_cast<int>(std::count_if(fds_.begin(), fds_.end(), [](const FdEntry& e) { return e.open; }));
}

int FakeV4l2::opens(const std::string& path) const { return node_at(path).opens; }

bool FakeV4l2::streaming(const std::string& path) const {
    const Device& d = *node_at(path).device;
    return d.streaming && !d.dead;
}

std::uint32_t FakeV4l2::frames_produced(const std::string& path) const { return node_at(path).device->sequence; }

int FakeV4l2::queued_buffers(const std::string& path) const {
    return static_cast<int>(node_at(path).device->queued.size);
}

std::int32_t FakeV4l2::control(const std::string& path, std::uint32_t id) const {
    const Node& node = node_at(path);
    const int i = control_index(id);
    if (i < 0 || !control_present(node.spec, static_cast<std::size_t>(i)))
        throw std::invalid_argument("FakeV4l2: node " + path + " has no control " + std::to_string(id));
    return node.device->controls[static_cast<std::size_t>(i)];
}

double FakeV4l2::frame_rate_hz(const std::string& path) const {
    const Node& node = node_at(path);
    return node.spec.formats[node.device->format].rates_hz[node.device->rate];
}

int FakeV4l2::mapped_regions() const { return static_cast<int>(mappings_.size()); }

// The clock and production.

std::int64_t FakeV4l2::now_ns() { return now_ns_; }

void FakeV4l2::advance_to(std::int64_t at_ns) {
    now_ns_ = std::max(now_ns_, at_ns);
    for (const auto& node : nodes_) catch_up(*node, now_ns_);
}

// Runs the node's events (plug changes, frame slots) up to to_ns in time order; a plug change at the
// same time as a frame comes first (an unplugged camera delivers nothing more).
void FakeV4l2::catch_up(Node& node, std::int64_t to_ns) {
    for (;;) {
        fake_v4l2_detail::PlugEvent* plug = nullptr;
        for (auto& e : node.plug_events)
            if (!e.fired && (plug == nullptr || e.at_ns < plug->at_ns)) plug = &e;
        Device& d = *node.device;
        std::int64_t slot = -1, frame_ns = kForever;
        if (d.streaming && !d.dead) {
            slot = fake_v4l2_detail::productive_slot(node, d, d.next_slot);
            if (slot >= 0) frame_ns = slot_ns(d.base_ns, d.period_ns, slot);
        }
        if (plug != nullptr && plug->at_ns <= to_ns && plug->at_ns <= frame_ns) {
            plug->fired = true;
            node.present = plug->plugged;
            if (!plug->plugged) d.dead = true;
            continue;
        }
        if (frame_ns > to_ns) return;
        d.next_slot = slot + 1;
        produce(node, d, frame_ns);
    }
}

std::int64_t FakeV4l2::next_event_ns() const {
    std::int64_t t = kForever;
    for (const auto& node : nodes_) {
        for (const auto& e : node->plug_events)
            if (!e.fired) t = std::min(t, e.at_ns);
        const Device& d = *node->device;
        if (!d.streaming || d.dead) continue;
        const std::int64_t slot = fake_v4l2_detail::productive_slot(*node, d, d.next_slot);
        if (slot >= 0) t = std::min(t, slot_ns(d.base_ns, d.period_ns, slot));
    }
    return t;
}

// One frame slot: takes the next sequence number; filled into the first queued buffer unless the driver
// loses it (scripted drop, or no buffer queued).
void FakeV4l2::produce(Node& node, Device& d, std::int64_t at_ns) {
    const std::uint32_t sequence = d.sequence++;
    const bool dropped = fake_v4l2_detail::fire(node.drops, sequence);
    bool error = fake_v4l2_detail::fire(node.errors, sequence);
    if (dropped || d.queued.size == 0) return;
    BufferPool& pool = *d.pool;
    const std::uint32_t index = d.queued.pop();
    BufferSlot& s = pool.slots[index];
    std::size_t bytes = std::min(d.frame.size(), pool.length);
    if (bytes < d.frame.size()) error = true;  // cut to fit: a driver flags an overrun buffer
    if (error) bytes /= 2;
    std::memcpy(pool.memory.get() + index * pool.stride, d.frame.data(), bytes);
    s.bytesused = static_cast<std::uint32_t>(bytes);
    s.error = error;
    s.sequence = sequence;
    s.timestamp = to_timeval(at_ns + node.spec.timestamp_offset_ns);
    s.state = BufferState::done;
    d.done.push(index);
}

// poll.

short FakeV4l2::ready_events(const pollfd& p) const {
    if (p.fd < 0) return 0;
    const FdEntry* e = entry(p.fd);
    if (e == nullptr) return POLLNVAL;
    const Device& d = *e->device;
    if (d.dead) return POLLERR | POLLHUP;
    // videobuf2's vb2_core_poll: nothing unless asked for input; POLLERR when not streaming or no QBUF yet.
    if ((p.events & (POLLIN | POLLRDNORM)) == 0) return 0;
    if (!d.streaming || d.waiting_for_buffers) return POLLERR;
    if (d.done.size > 0) return static_cast<short>(p.events & (POLLIN | POLLRDNORM));
    return 0;
}

int FakeV4l2::scan(pollfd* fds, nfds_t nfds) const {
    int ready = 0;
    for (nfds_t i = 0; i < nfds; ++i) {
        fds[i].revents = ready_events(fds[i]);
        if (fds[i].revents != 0) ++ready;
    }
    return ready;
}

// Whether waiting can ever make one of the fds ready: a stream with a buffer to fill, or an unplug to come.
bool FakeV4l2::can_become_ready(const pollfd* fds, nfds_t nfds) const {
    for (nfds_t i = 0; i < nfds; ++i) {
        const FdEntry* e = entry(fds[i].fd);
        if (fds[i].fd < 0 || e == nullptr) continue;
        const Device& d = *e->device;
        if (d.dead) continue;
        if (e->node->device.get() == &d)
            for (const auto& ev : e->node->plug_events)
                if (!ev.fired && !ev.plugged) return true;
        if ((fds[i].events & (POLLIN | POLLRDNORM)) != 0 && d.streaming && d.queued.size > 0 &&
            fake_v4l2_detail::productive_slot(*e->node, d, d.next_slot) >= 0)
            return true;
    }
    return false;
}

int FakeV4l2::poll(pollfd* fds, nfds_t nfds, int timeout_ms) {
    if (fds == nullptr || nfds == 0) {  // a sleep
        advance_to(now_ns_ + (timeout_ms < 0 ? kNsPerS : timeout_ms * kNsPerMs));
        return 0;
    }
    int ready = scan(fds, nfds);
    if (ready > 0 || timeout_ms == 0) return ready;
    // Nothing can ever come: a real poll would hang; a second passes instead.
    if (timeout_ms < 0 && !can_become_ready(fds, nfds)) {
        advance_to(now_ns_ + kNsPerS);
        return scan(fds, nfds);
    }
    const std::int64_t deadline_ns = timeout_ms < 0 ? kForever : now_ns_ + timeout_ms * kNsPerMs;
    for (;;) {
        const std::int64_t next_ns = next_event_ns();
        if (next_ns > deadline_ns || next_ns == kForever) {
            advance_to(deadline_ns == kForever ? now_ns_ + kNsPerS : deadline_ns);
            return scan(fds, nfds);
        }
        advance_to(next_ns);
        ready = scan(fds, nfds);
        if (ready > 0) return ready;
    }
}

// open / close / mmap / munmap.

int FakeV4l2::open(const char* path, int flags) {
    const roomsense::app::HeapCountPause kernel_side;
    if (path == nullptr) return fail(EFAULT);
    for (const auto& node : nodes_) {
        if (node->spec.path != path) continue;
        if (!node->present) return fail(ENOENT);
        if (node->device->dead) node->device = std::make_shared<Device>(node->spec);  // replugged: fresh state
        ++node->opens;
        fds_.push_back({node->device, node.get(), true, (flags & O_NONBLOCK) != 0});
        return kFirstFd + static_cast<int>(fds_.size() - 1);
    }
    return fail(ENOENT);
}

// Closing the buffers' owner stops the stream and frees the buffers (vb2_fop_release); mapped memory
// lives on with its mappings.
int FakeV4l2::close(int fd) {
    FdEntry* e = entry(fd);
    if (e == nullptr) return fail(EBADF);
    Device& d = *e->device;
    if (d.owner_fd == fd) {
        d.streaming = false;
        fake_v4l2_detail::cancel_queues(d);
        d.pool.reset();
        d.owner_fd = -1;
        d.waiting_for_buffers = true;
    }
    e->open = false;
    e->device.reset();
    return 0;
}

void* FakeV4l2::mmap(std::size_t length, int prot, int flags, int fd, off_t offset) {
    const roomsense::app::HeapCountPause kernel_side;
    const auto refuse = [](int error) {
        errno = error;
        return MAP_FAILED;
    };
    FdEntry* e = entry(fd);
    if (e == nullptr) return refuse(EBADF);
    Device& d = *e->device;
    if (d.dead) return refuse(ENODEV);
    // vb2_mmap: a capture buffer is mapped shared and readable, at a buffer's offset, at most its length.
    if ((flags & MAP_SHARED) == 0 || (flags & MAP_PRIVATE) != 0 || (prot & PROT_READ) == 0) return refuse(EINVAL);
    if (!d.pool || offset < 0) return refuse(EINVAL);
    BufferPool& pool = *d.pool;
    const auto at = static_cast<std::size_t>(offset);
    if (at % pool.stride != 0 || at / pool.stride >= pool.slots.size()) return refuse(EINVAL);
    if (length != pool.length) return refuse(EINVAL);
    const auto index = static_cast<std::uint32_t>(at / pool.stride);
    std::uint8_t* address = pool.memory.get() + at;
    ++pool.slots[index].maps;
    mappings_.push_back({address, length, d.pool, index});
    return address;
}

int FakeV4l2::munmap(void* address, std::size_t length) {
    for (auto it = mappings_.begin(); it != mappings_.end(); ++it) {
        if (it->address != address || it->length != length) continue;
        --it->pool->slots[it->index].maps;
        mappings_.erase(it);  // the last mapping of a released pool frees its memory
        return 0;
    }
    return fail(EINVAL);
}

// ioctl.

// Setting a stream up (open, formats, REQBUFS, mmap, STREAMON) allocates the driver's state and
// buffers: kernel memory on a board, so not counted against the process. QBUF, DQBUF and poll, the
// calls of every frame, are counted like the process's own (and take nothing).
int FakeV4l2::ioctl(int fd, unsigned long request, void* arg) {
    if (request == VIDIOC_DQBUF || request == VIDIOC_QBUF) return dispatch(fd, request, arg);
    const roomsense::app::HeapCountPause kernel_side;
    return dispatch(fd, request, arg);
}

int FakeV4l2::dispatch(int fd, unsigned long request, void* arg) {
    FdEntry* e = entry(fd);
    if (e == nullptr) return fail(EBADF);
    Device& d = *e->device;
    if (d.dead) return fail(ENODEV);  // the V4L2 core, once the device is unregistered
    const Node& n = *e->node;
    switch (request) {
        case VIDIOC_QUERYCAP:
        case VIDIOC_ENUM_FMT:
        case VIDIOC_ENUM_FRAMESIZES:
        case VIDIOC_ENUM_FRAMEINTERVALS:
        case VIDIOC_G_FMT:
        case VIDIOC_TRY_FMT:
        case VIDIOC_S_FMT:
        case VIDIOC_REQBUFS:
        case VIDIOC_QUERYBUF:
        case VIDIOC_QBUF:
        case VIDIOC_DQBUF:
        case VIDIOC_STREAMON:
        case VIDIOC_STREAMOFF:
        case VIDIOC_G_PARM:
        case VIDIOC_S_PARM:
        case VIDIOC_QUERYCTRL:
        case VIDIOC_QUERYMENU:
        case VIDIOC_G_CTRL:
        case VIDIOC_S_CTRL: break;
        default: return fail(ENOTTY);
    }
    if (arg == nullptr) return fail(EFAULT);
    switch (request) {
        case VIDIOC_QUERYCAP: return querycap(n, *static_cast<v4l2_capability*>(arg));
        case VIDIOC_ENUM_FMT: return enum_fmt(n, *static_cast<v4l2_fmtdesc*>(arg));
        case VIDIOC_ENUM_FRAMESIZES: return enum_framesizes(n, *static_cast<v4l2_frmsizeenum*>(arg));
        case VIDIOC_ENUM_FRAMEINTERVALS: return enum_frameintervals(n, *static_cast<v4l2_frmivalenum*>(arg));
        case VIDIOC_G_FMT: return g_fmt(n, d, *static_cast<v4l2_format*>(arg));
        case VIDIOC_TRY_FMT: return try_fmt(n, *static_cast<v4l2_format*>(arg), false, nullptr);
        case VIDIOC_S_FMT: return try_fmt(n, *static_cast<v4l2_format*>(arg), true, &d);
        case VIDIOC_REQBUFS: return reqbufs(fd, n, d, *static_cast<v4l2_requestbuffers*>(arg));
        case VIDIOC_QUERYBUF: return querybuf(d, *static_cast<v4l2_buffer*>(arg));
        case VIDIOC_QBUF: return qbuf(fd, d, *static_cast<v4l2_buffer*>(arg));
        case VIDIOC_DQBUF: return dqbuf(fd, *e, d, *static_cast<v4l2_buffer*>(arg));
        case VIDIOC_STREAMON: return streamon(fd, n, d, *static_cast<const int*>(arg));
        case VIDIOC_STREAMOFF: return streamoff(fd, d, *static_cast<const int*>(arg));
        case VIDIOC_G_PARM: return g_parm(n, d, *static_cast<v4l2_streamparm*>(arg));
        case VIDIOC_S_PARM: return s_parm(n, d, *static_cast<v4l2_streamparm*>(arg));
        case VIDIOC_QUERYCTRL: return queryctrl(n, d, *static_cast<v4l2_queryctrl*>(arg));
        case VIDIOC_QUERYMENU: return querymenu(n, *static_cast<v4l2_querymenu*>(arg));
        case VIDIOC_G_CTRL: return g_ctrl(n, d, *static_cast<v4l2_control*>(arg));
        default: return s_ctrl(n, d, *static_cast<v4l2_control*>(arg));
    }
}

int FakeV4l2::querycap(const Node& node, v4l2_capability& cap) const {
    std::memset(&cap, 0, sizeof cap);
    copy_text(cap.driver, sizeof cap.driver, node.spec.driver.c_str());
    copy_text(cap.card, sizeof cap.card, node.spec.card.c_str());
    copy_text(cap.bus_info, sizeof cap.bus_info, node.spec.bus_info.c_str());
    cap.version = LINUX_VERSION_CODE;
    cap.capabilities = node.spec.device_caps | V4L2_CAP_DEVICE_CAPS;
    cap.device_caps = node.spec.device_caps;
    return 0;
}

int FakeV4l2::enum_fmt(const Node& node, v4l2_fmtdesc& desc) const {
    if (desc.type != kCapture || desc.index >= node.spec.formats.size()) return fail(EINVAL);
    const std::uint32_t index = desc.index;
    const std::uint32_t fourcc = node.spec.formats[index].fourcc;
    std::memset(&desc, 0, sizeof desc);
    desc.index = index;
    desc.type = kCapture;
    desc.flags = fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
    copy_text(desc.description, sizeof desc.description, description_of(fourcc));
    desc.pixelformat = fourcc;
    return 0;
}

int FakeV4l2::enum_framesizes(const Node& node, v4l2_frmsizeenum& size) const {
    for (const FakeFormat& f : node.spec.formats) {
        if (f.fourcc != size.pixel_format) continue;
        if (size.index >= f.sizes.size()) return fail(EINVAL);
        const cv::Size s = f.sizes[size.index];
        size.type = V4L2_FRMSIZE_TYPE_DISCRETE;
        std::memset(&size.stepwise, 0, sizeof size.stepwise);
        size.discrete.width = static_cast<std::uint32_t>(s.width);
        size.discrete.height = static_cast<std::uint32_t>(s.height);
        size.reserved[0] = size.reserved[1] = 0;
        return 0;
    }
    return fail(EINVAL);
}

int FakeV4l2::enum_frameintervals(const Node& node, v4l2_frmivalenum& interval) const {
    for (std::size_t fi = 0; fi < node.spec.formats.size(); ++fi) {
        const FakeFormat& f = node.spec.formats[fi];
        if (f.fourcc != interval.pixel_format) continue;
        const cv::Size wanted(static_cast<int>(interval.width), static_cast<int>(interval.height));
        if (std::find(f.sizes.begin(), f.sizes.end(), wanted) == f.sizes.end()) return fail(EINVAL);
        if (interval.index >= f.rates_hz.size()) return fail(EINVAL);
        const Fraction fr = node.intervals[fi][interval.index];
        interval.type = V4L2_FRMIVAL_TYPE_DISCRETE;
        std::memset(&interval.stepwise, 0, sizeof interval.stepwise);
        interval.discrete.numerator = fr.numerator;
        interval.discrete.denominator = fr.denominator;
        interval.reserved[0] = interval.reserved[1] = 0;
        return 0;
    }
    return fail(EINVAL);
}

int FakeV4l2::g_fmt(const Node& node, const Device& device, v4l2_format& format) const {
    if (format.type != kCapture) return fail(EINVAL);
    fake_v4l2_detail::fill_pix(format.fmt.pix, node.spec.formats[device.format].fourcc, device.size);
    return 0;
}

// TRY_FMT and S_FMT: drivers adjust what they cannot do rather than fail: an unknown pixelformat becomes
// the first format, the size the nearest the format offers.
int FakeV4l2::try_fmt(const Node& node, v4l2_format& format, bool set, Device* device) const {
    if (format.type != kCapture) return fail(EINVAL);
    if (set && device->pool) return fail(EBUSY);  // vb2_is_busy: buffers allocated
    std::size_t fi = 0;
    for (std::size_t i = node.spec.formats.size(); i-- > 0;)  // the first match, else the first format
        if (node.spec.formats[i].fourcc == format.fmt.pix.pixelformat) fi = i;
    const FakeFormat& f = node.spec.formats[fi];
    const cv::Size size = f.sizes[nearest_size(f, format.fmt.pix.width, format.fmt.pix.height)];
    if (set) {
        const double rate_hz = node.spec.formats[device->format].rates_hz[device->rate];
        device->format = fi;
        device->size = size;
        device->rate = node.spec.has_frame_rate ? nearest_rate(f, rate_hz) : 0;
    }
    fake_v4l2_detail::fill_pix(format.fmt.pix, f.fourcc, size);
    return 0;
}

int FakeV4l2::reqbufs(int fd, const Node& node, Device& d, v4l2_requestbuffers& req) {
    if (req.type != kCapture || req.memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
    if (d.owner_fd >= 0 && d.owner_fd != fd) return fail(EBUSY);  // another fd owns the buffers
    req.capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
    req.flags = 0;
    std::memset(req.reserved, 0, sizeof req.reserved);
    if (req.count == 0) {
        if (d.pool) {
            if (d.streaming) return fail(EBUSY);
            // Without V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS, mapped buffers cannot be freed.
            for (const BufferSlot& s : d.pool->slots)
                if (s.maps > 0) return fail(EBUSY);
            fake_v4l2_detail::cancel_queues(d);
            d.pool.reset();
        }
        d.owner_fd = -1;
        return 0;
    }
    if (d.pool) return fail(EBUSY);
    const auto count = std::clamp<std::uint32_t>(req.count, 2, static_cast<std::uint32_t>(node.spec.max_buffers));
    auto pool = std::make_shared<BufferPool>();
    pool->length = size_image(node.spec.formats[d.format].fourcc, d.size);
    pool->stride = (pool->length + kPageBytes - 1) / kPageBytes * kPageBytes;
    pool->memory = std::make_unique<std::uint8_t[]>(pool->stride * count);  // zeroed
    pool->slots.resize(count);
    d.pool = std::move(pool);
    d.queued.reset(count);
    d.done.reset(count);
    d.owner_fd = fd;
    d.waiting_for_buffers = true;
    req.count = count;
    return 0;
}

int FakeV4l2::querybuf(const Device& d, v4l2_buffer& buffer) const {
    if (buffer.type != kCapture || !d.pool || buffer.index >= d.pool->slots.size()) return fail(EINVAL);
    fake_v4l2_detail::fill_buffer(buffer, *d.pool, buffer.index);
    return 0;
}

int FakeV4l2::qbuf(int fd, Device& d, v4l2_buffer& buffer) {
    if (d.owner_fd >= 0 && d.owner_fd != fd) return fail(EBUSY);
    if (buffer.type != kCapture || buffer.memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
    if (!d.pool || buffer.index >= d.pool->slots.size()) return fail(EINVAL);
    const std::uint32_t index = buffer.index;
    BufferSlot& s = d.pool->slots[index];
    if (s.state != BufferState::dequeued) return fail(EINVAL);
    s.state = BufferState::queued;
    s.bytesused = 0;
    s.error = false;
    d.queued.push(index);
    d.waiting_for_buffers = false;
    fake_v4l2_detail::fill_buffer(buffer, *d.pool, index);
    return 0;
}

int FakeV4l2::dqbuf(int fd, const FdEntry& fd_entry, Device& d, v4l2_buffer& buffer) {
    if (d.owner_fd >= 0 && d.owner_fd != fd) return fail(EBUSY);
    if (buffer.type != kCapture) return fail(EINVAL);
    if (!d.streaming) return fail(EINVAL);  // vb2: "streaming off, will not wait for buffers"
    if (d.done.size == 0) {
        if (fd_entry.nonblocking) return fail(EAGAIN);
        // Blocking: wait as poll would. If no buffer can ever come, a real DQBUF hangs; here a second
        // passes and the call is interrupted (EINTR) instead.
        pollfd p{fd, POLLIN | POLLRDNORM, 0};
        if (!can_become_ready(&p, 1)) {
            advance_to(now_ns_ + kNsPerS);
            return fail(EINTR);
        }
        poll(&p, 1, -1);
        if (d.dead) return fail(ENODEV);
        if (d.done.size == 0) return fail(EINTR);
    }
    const std::uint32_t index = d.done.pop();
    fake_v4l2_detail::fill_buffer(buffer, *d.pool, index);  // DONE (and ERROR) as the buffer left the queue
    d.pool->slots[index].state = BufferState::dequeued;
    return 0;
}

int FakeV4l2::streamon(int fd, const Node& node, Device& d, int type) {
    if (type != static_cast<int>(kCapture)) return fail(EINVAL);
    if (d.owner_fd >= 0 && d.owner_fd != fd) return fail(EBUSY);
    if (!d.pool) return fail(EINVAL);  // vb2: no buffers allocated
    if (d.streaming) return 0;
    d.frame = render_frame(node.spec.image, node.spec.formats[d.format].fourcc, d.size);
    d.streaming = true;
    d.base_ns = now_ns_ + node.spec.phase_ns;
    d.period_ns = period_of(node.intervals[d.format][d.rate]);
    d.next_slot = 0;
    d.sequence = 0;
    return 0;
}

int FakeV4l2::streamoff(int fd, Device& d, int type) {
    if (type != static_cast<int>(kCapture)) return fail(EINVAL);
    if (d.owner_fd >= 0 && d.owner_fd != fd) return fail(EBUSY);
    d.streaming = false;
    fake_v4l2_detail::cancel_queues(d);
    d.waiting_for_buffers = true;
    return 0;
}

int FakeV4l2::g_parm(const Node& node, const Device& d, v4l2_streamparm& parm) const {
    if (parm.type != kCapture) return fail(EINVAL);
    std::memset(&parm.parm, 0, sizeof parm.parm);
    parm.parm.capture.capability = node.spec.has_frame_rate ? V4L2_CAP_TIMEPERFRAME : 0;
    const Fraction f = node.intervals[d.format][d.rate];
    parm.parm.capture.timeperframe.numerator = f.numerator;
    parm.parm.capture.timeperframe.denominator = f.denominator;
    return 0;
}

// S_PARM: the supported rate nearest the one asked for (a zero fraction resets to the default, as the
// spec has it); refused while streaming, as uvcvideo does. Without a settable rate it changes nothing.
int FakeV4l2::s_parm(const Node& node, Device& d, v4l2_streamparm& parm) {
    if (parm.type != kCapture) return fail(EINVAL);
    if (node.spec.has_frame_rate) {
        if (d.streaming) return fail(EBUSY);
        const v4l2_fract asked = parm.parm.capture.timeperframe;
        const FakeFormat& f = node.spec.formats[d.format];
        d.rate = asked.numerator == 0 || asked.denominator == 0
                     ? 0
                     : nearest_rate(f, static_cast<double>(asked.denominator) / asked.numerator);
    }
    return g_parm(node, d, parm);
}

int FakeV4l2::queryctrl(const Node& node, const Device& d, v4l2_queryctrl& query) const {
    int found = -1;
    if ((query.id & V4L2_CTRL_FLAG_NEXT_CTRL) != 0) {
        const std::uint32_t after = query.id & ~(V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND);
        for (std::size_t i = 0; i < kControls.size() && found < 0; ++i)
            if (kControls[i].id > after && control_present(node.spec, i)) found = static_cast<int>(i);
    } else {
        found = control_index(query.id);
        if (found >= 0 && !control_present(node.spec, static_cast<std::size_t>(found))) found = -1;
    }
    if (found < 0) return fail(EINVAL);
    const auto i = static_cast<std::size_t>(found);
    const ControlInfo& c = kControls[i];
    std::memset(&query, 0, sizeof query);
    query.id = c.id;
    query.type = c.type;
    copy_text(query.name, sizeof query.name, c.name);
    query.minimum = c.minimum;
    query.maximum = c.maximum;
    query.step = c.step;
    query.default_value = c.default_value;
    query.flags = control_inactive(d.controls, i) ? V4L2_CTRL_FLAG_INACTIVE : 0;
    return 0;
}

int FakeV4l2::querymenu(const Node& node, v4l2_querymenu& menu) const {
    if (menu.id != V4L2_CID_EXPOSURE_AUTO || !node.spec.has_exposure_controls || menu.index >= kExposureMenu.size())
        return fail(EINVAL);
    copy_text(menu.name, sizeof menu.name, kExposureMenu[menu.index]);
    menu.reserved = 0;
    return 0;
}

int FakeV4l2::g_ctrl(const Node& node, const Device& d, v4l2_control& ctrl) const {
    const int i = control_index(ctrl.id);
    if (i < 0 || !control_present(node.spec, static_cast<std::size_t>(i))) return fail(EINVAL);
    ctrl.value = d.controls[static_cast<std::size_t>(i)];
    return 0;
}

// S_CTRL: out of range is ERANGE (the V4L2 API's error); an inactive control still takes its value.
int FakeV4l2::s_ctrl(const Node& node, Device& d, v4l2_control& ctrl) {
    const int i = control_index(ctrl.id);
    if (i < 0 || !control_present(node.spec, static_cast<std::size_t>(i))) return fail(EINVAL);
    const ControlInfo& c = kControls[static_cast<std::size_t>(i)];
    if (ctrl.value < c.minimum || ctrl.value > c.maximum) return fail(ERANGE);
    d.controls[static_cast<std::size_t>(i)] = ctrl.value;
    return 0;
}

}  // namespace roomsense::testing
