// roomsense_libcamera.so: the libcamera source (libcamera_source.hpp says why it is a module).
// Two cameras stream YUV420 (its Y plane is the grey image) into buffers of a FrameBufferAllocator,
// mapped once; one Request per buffer, made once and reused. libcamera calls on_completed on its
// own thread: it only puts the request into a single-producer single-consumer ring and writes the
// eventfd; next(), on the loop's thread, polls the eventfd, pairs left and right by their sensor
// timestamps within max_skew (as the V4L2 source does), copies the Y planes and requeues.
#include "hal/source/libcamera/libcamera_source.hpp"

#include "hal/clock.hpp"
#include "hal/format.hpp"

#include <libcamera/libcamera.h>

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <dirent.h>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace roomsense::hal::libcam {
namespace {

using libcamera::Camera;
using libcamera::CameraConfiguration;
using libcamera::CameraManager;
using libcamera::FrameBuffer;
using libcamera::FrameMetadata;
using libcamera::Request;
using libcamera::Stream;
using libcamera::StreamRole;

int thread_count() {
    int n = 0;
    if (DIR* d = opendir("/proc/self/task")) {
        while (const dirent* e = readdir(d))
            if (e->d_name[0] != '.') ++n;
        closedir(d);
    }
    return n;
}

// The one CameraManager of the process (libcamera allows one).
CameraManager& manager() {
    static std::unique_ptr<CameraManager> cm = [] {
        auto m = std::make_unique<CameraManager>();
        const int r = m->start();
        if (r != 0)
            throw std::runtime_error(format_text("libcamera: CameraManager::start failed: %s", std::strerror(-r)));
        return m;
    }();
    return *cm;
}

std::shared_ptr<Camera> find_camera(const std::string& which) {
    const auto cameras = manager().cameras();
    if (cameras.empty())
        throw std::runtime_error(format_text("libcamera %s: no camera found ('roomsense devices' lists what it sees)",
                                             CameraManager::version().c_str()));
    char* end = nullptr;
    const long index = std::strtol(which.c_str(), &end, 10);
    if (!which.empty() && *end == '\0') {
        if (index < 0 || index >= static_cast<long>(cameras.size()))
            throw std::runtime_error(format_text("libcamera: camera %ld asked, %zu found", index, cameras.size()));
        return cameras[static_cast<std::size_t>(index)];
    }
    auto camera = manager().get(which);
    if (!camera) throw std::runtime_error("libcamera: no camera with id '" + which + "'");
    return camera;
}

// The completed requests of all cameras, from libcamera's thread to the loop's: one producer, one
// consumer, a fixed capacity of at least all requests there are, so a push never fails.
class CompletedRing {
public:
    void reserve(std::size_t capacity) { slots_.assign(capacity, nullptr); }
    void push(Request* r) {
        const std::size_t tail = tail_.load(std::memory_order_relaxed);
        slots_[tail % slots_.size()] = r;
        tail_.store(tail + 1, std::memory_order_release);
    }
    Request* pop() {
        const std::size_t head = head_.load(std::memory_order_relaxed);
        if (head == tail_.load(std::memory_order_acquire)) return nullptr;
        Request* r = slots_[head % slots_.size()];
        head_.store(head + 1, std::memory_order_release);
        return r;
    }

private:
    std::vector<Request*> slots_;
    std::atomic<std::size_t> head_{0}, tail_{0};
};

class LibcameraSource final : public StereoSource {
public:
    explicit LibcameraSource(const LibcameraOptions& o) : options_(o) {
        event_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
        if (event_fd_ < 0) throw std::runtime_error(format_text("libcamera: eventfd: %s", std::strerror(errno)));
        side_[0].camera = find_camera(o.left_camera);
        side_[1].camera = find_camera(o.right_camera);
        if (side_[0].camera == side_[1].camera)
            throw std::runtime_error("libcamera: left and right are the same camera (" + side_[0].camera->id() + ")");
        std::size_t requests = 0;
        for (int i = 0; i < 2; ++i) requests += configure(i);
        ring_.reserve(requests + 1);
        for (int i = 0; i < 2; ++i) start(i);
        left_.create(o.height, o.width, CV_8UC1);
        right_.create(o.height, o.width, CV_8UC1);
        period_ns_ = static_cast<std::int64_t>(1e9 / o.frame_rate_hz);
        last_pair_ns_ = now_ns();
        description_ = format_text(
            "libcamera %s: %s + %s, YUV420 (Y) %dx%d, %.2f Hz asked, %d buffers each; libcamera runs "
            "%d threads of its own beside the loop's one",
            CameraManager::version().c_str(), side_[0].camera->id().c_str(), side_[1].camera->id().c_str(), o.width,
            o.height, o.frame_rate_hz, o.buffers, thread_count() - 1);
    }

    ~LibcameraSource() override {
        for (auto& s : side_) {
            if (s.started) s.camera->stop();
            if (s.camera) s.camera->requestCompleted.disconnect(this);
            for (auto& m : s.maps) munmap(m.address, m.length);
            s.requests.clear();
            s.allocator.reset();
            if (s.acquired) s.camera->release();
        }
        if (event_fd_ >= 0) close(event_fd_);
    }

    const StereoCalibration& calibration() const override { return calibration_; }
    cv::Size frame_size() const override { return {options_.width, options_.height}; }
    int left_type() const override { return CV_8UC1; }
    int right_type() const override { return CV_8UC1; }
    const char* description() const override { return description_.c_str(); }
    std::string summary() const override {
        return format_text(
            "roomsense: libcamera: %llu pairs, %llu frames dropped unpaired, %llu error frames, %llu stall "
            "reports\n",
            static_cast<unsigned long long>(pairs_), static_cast<unsigned long long>(skew_drops_),
            static_cast<unsigned long long>(error_frames_), static_cast<unsigned long long>(stalls_));
    }

    NextResult next(StereoFrame& frame) override {
        frame.valid = false;
        frame.stalled = false;
        frame.reason[0] = '\0';
        frame.odometry = {};
        frame.left = left_;
        frame.right = right_;
        for (;;) {
            take_completed();
            Request*& l = side_[0].held;
            Request*& r = side_[1].held;
            if (l != nullptr && r != nullptr) {
                const std::int64_t skew = timestamp(r) - timestamp(l);
                if (skew > options_.max_skew_ns || skew < -options_.max_skew_ns) {
                    ++skew_drops_;
                    requeue(skew > 0 ? 0 : 1);
                    continue;
                }
                frame.t_ns = timestamp(l);
                frame.skew_ns = skew;
                frame.sequence = sequence_base_ + buffer_of(0, l)->metadata().sequence - first_sequence(0);
                last_sequence_ = frame.sequence;
                convert(frame);
                requeue(0);
                requeue(1);
                last_pair_ns_ = now_ns();
                return NextResult::Frame;
            }
            const std::int64_t now = now_ns();
            const std::int64_t stall_ns = options_.stall_periods * period_ns_;
            if (now - last_pair_ns_ >= stall_ns) {
                ++stalls_;
                frame.invalidate("no pair from libcamera for %lld ms (%d frame periods): the camera stalled",
                                 static_cast<long long>((now - last_pair_ns_) / 1'000'000), options_.stall_periods);
                frame.stalled = true;
                frame.t_ns = now;
                frame.sequence = last_sequence_;
                last_pair_ns_ = now;
                return NextResult::Frame;
            }
            pollfd p{event_fd_, POLLIN, 0};
            const int timeout_ms = static_cast<int>((last_pair_ns_ + stall_ns - now) / 1'000'000) + 1;
            if (poll(&p, 1, timeout_ms) < 0 && errno == EINTR) {
                frame.invalidate("interrupted by a signal while waiting for a frame");
                frame.t_ns = now;
                frame.sequence = last_sequence_;
                return NextResult::Frame;
            }
            std::uint64_t count = 0;
            if (read(event_fd_, &count, sizeof count) < 0 && errno != EAGAIN) {
                frame.invalidate("libcamera: eventfd read: %s", std::strerror(errno));
                return NextResult::Frame;
            }
        }
    }

private:
    struct Mapping {
        void* address = nullptr;
        std::size_t length = 0;
        const std::uint8_t* y = nullptr;  // the Y plane in the mapping
    };
    struct Side {
        std::shared_ptr<Camera> camera;
        bool acquired = false, started = false;
        std::unique_ptr<CameraConfiguration> config;
        Stream* stream = nullptr;
        unsigned stride = 0;
        std::unique_ptr<libcamera::FrameBufferAllocator> allocator;
        std::vector<std::unique_ptr<Request>> requests;
        std::vector<Mapping> maps;  // by request cookie
        Request* held = nullptr;    // the newest completed request not yet paired
        bool have_first = false;
        unsigned first_sequence = 0;
    };

    static std::int64_t now_ns() { return monotonic_ns(); }

    std::size_t configure(int i) {
        Side& s = side_[i];
        const char* id = s.camera->id().c_str();
        if (s.camera->acquire() != 0) throw std::runtime_error(format_text("libcamera: camera %s is in use", id));
        s.acquired = true;
        s.config = s.camera->generateConfiguration({StreamRole::Viewfinder});
        if (!s.config || s.config->size() != 1)
            throw std::runtime_error(format_text("libcamera: camera %s has no viewfinder stream", id));
        libcamera::StreamConfiguration& sc = s.config->at(0);
        sc.pixelFormat = libcamera::formats::YUV420;
        sc.size = {static_cast<unsigned>(options_.width), static_cast<unsigned>(options_.height)};
        sc.bufferCount = static_cast<unsigned>(options_.buffers);
        const auto status = s.config->validate();
        if (status == CameraConfiguration::Invalid || sc.pixelFormat != libcamera::formats::YUV420 ||
            sc.size.width != static_cast<unsigned>(options_.width) ||
            sc.size.height != static_cast<unsigned>(options_.height)) {
            std::string sizes;
            for (const auto& size : sc.formats().sizes(libcamera::formats::YUV420))
                sizes += (sizes.empty() ? "" : ", ") + size.toString();
            throw std::runtime_error(format_text(
                "libcamera: camera %s does not give YUV420 %dx%d (it would give %s; YUV420 "
                "sizes: %s)",
                id, options_.width, options_.height, sc.toString().c_str(), sizes.empty() ? "none" : sizes.c_str()));
        }
        if (s.camera->configure(s.config.get()) != 0)
            throw std::runtime_error(format_text("libcamera: camera %s refused its configuration", id));
        s.stream = sc.stream();
        s.stride = sc.stride;
        s.allocator = std::make_unique<libcamera::FrameBufferAllocator>(s.camera);
        if (s.allocator->allocate(s.stream) < 0)
            throw std::runtime_error(format_text("libcamera: camera %s: buffers cannot be allocated", id));
        const auto& buffers = s.allocator->buffers(s.stream);
        for (std::size_t k = 0; k < buffers.size(); ++k) {
            FrameBuffer* b = buffers[k].get();
            const FrameBuffer::Plane& y = b->planes()[0];
            // The planes share one dmabuf on most pipelines: map the whole of it once.
            const std::size_t length = y.offset + y.length;
            void* address = mmap(nullptr, length, PROT_READ, MAP_SHARED, y.fd.get(), 0);
            if (address == MAP_FAILED)
                throw std::runtime_error(
                    format_text("libcamera: camera %s: mmap of a buffer: %s", id, std::strerror(errno)));
            s.maps.push_back({address, length, static_cast<const std::uint8_t*>(address) + y.offset});
            auto request = s.camera->createRequest(static_cast<std::uint64_t>(i) << 32 | k);
            if (!request || request->addBuffer(s.stream, b) != 0)
                throw std::runtime_error(format_text("libcamera: camera %s: a request cannot be made", id));
            s.requests.push_back(std::move(request));
        }
        s.camera->requestCompleted.connect(this, &LibcameraSource::on_completed);
        return s.requests.size();
    }

    void start(int i) {
        Side& s = side_[i];
        libcamera::ControlList controls;
        const std::int64_t frame_us = static_cast<std::int64_t>(1e6 / options_.frame_rate_hz);
        const std::int64_t limits[2] = {frame_us, frame_us};
        controls.set(libcamera::controls::FrameDurationLimits, libcamera::Span<const std::int64_t, 2>(limits));
        if (options_.fixed_exposure) {
            controls.set(libcamera::controls::AeEnable, false);
            controls.set(libcamera::controls::ExposureTime, options_.exposure_us);
            controls.set(libcamera::controls::AnalogueGain, options_.analogue_gain);
        }
        if (s.camera->start(&controls) != 0)
            throw std::runtime_error(format_text("libcamera: camera %s does not start", s.camera->id().c_str()));
        s.started = true;
        for (auto& r : s.requests)
            if (s.camera->queueRequest(r.get()) != 0)
                throw std::runtime_error(
                    format_text("libcamera: camera %s: a request cannot be queued", s.camera->id().c_str()));
    }

    // libcamera's thread: hand over, nothing else.
    void on_completed(Request* request) {
        if (request->status() == Request::RequestCancelled) return;
        ring_.push(request);
        const std::uint64_t one = 1;
        [[maybe_unused]] const ssize_t n = write(event_fd_, &one, sizeof one);
    }

    FrameBuffer* buffer_of(int i, Request* r) const { return r->buffers().at(side_[i].stream); }

    std::int64_t timestamp(Request* r) const {
        const auto sensor = r->metadata().get(libcamera::controls::SensorTimestamp);
        const int i = static_cast<int>(r->cookie() >> 32);
        return sensor ? *sensor : static_cast<std::int64_t>(buffer_of(i, r)->metadata().timestamp);
    }

    unsigned first_sequence(int i) const { return side_[i].first_sequence; }

    void take_completed() {
        while (Request* r = ring_.pop()) {
            const int i = static_cast<int>(r->cookie() >> 32);
            Side& s = side_[i];
            if (!s.have_first) {
                s.have_first = true;
                s.first_sequence = buffer_of(i, r)->metadata().sequence;
            }
            if (s.held != nullptr) requeue(i);
            s.held = r;
        }
    }

    void requeue(int i) {
        Side& s = side_[i];
        if (s.held == nullptr) return;
        s.held->reuse(Request::ReuseBuffers);
        s.camera->queueRequest(s.held);
        s.held = nullptr;
    }

    void convert(StereoFrame& frame) {
        cv::Mat* out[2] = {&left_, &right_};
        for (int i = 0; i < 2; ++i) {
            Side& s = side_[i];
            const FrameBuffer* b = buffer_of(i, s.held);
            if (b->metadata().status != FrameMetadata::FrameSuccess) {
                ++error_frames_;
                frame.invalidate("libcamera: camera %s (sequence %u): the frame came back with an error",
                                 s.camera->id().c_str(), b->metadata().sequence);
                return;
            }
            const auto index = static_cast<std::size_t>(s.held->cookie() & 0xffffffffu);
            const cv::Mat y(options_.height, options_.width, CV_8UC1, const_cast<std::uint8_t*>(s.maps[index].y),
                            s.stride);
            y.copyTo(*out[i]);
        }
        frame.valid = true;
        ++pairs_;
    }

    LibcameraOptions options_;
    StereoCalibration calibration_;  // the loader wraps this source with the checked calibration
    Side side_[2];
    CompletedRing ring_;
    int event_fd_ = -1;
    cv::Mat left_, right_;
    std::int64_t period_ns_ = 0, last_pair_ns_ = 0;
    std::uint64_t sequence_base_ = 0, last_sequence_ = 0;
    std::uint64_t pairs_ = 0, skew_drops_ = 0, error_frames_ = 0, stalls_ = 0;
    std::string description_;
};

}  // namespace
}  // namespace roomsense::hal::libcam

extern "C" __attribute__((visibility("default"))) roomsense::hal::StereoSource* roomsense_libcamera_open(
    const roomsense::hal::libcam::LibcameraOptions& options) {
    return new roomsense::hal::libcam::LibcameraSource(options);
}

extern "C" __attribute__((visibility("default"))) std::string roomsense_libcamera_list() {
    using namespace roomsense::hal::libcam;
    using roomsense::hal::format_text;
    std::string out;
    const auto cameras = manager().cameras();
    out += format_text("libcamera %s: %zu camera%s\n", CameraManager::version().c_str(), cameras.size(),
                       cameras.size() == 1 ? "" : "s");
    for (std::size_t i = 0; i < cameras.size(); ++i) {
        const auto& camera = cameras[i];
        const auto model = camera->properties().get(libcamera::properties::Model);
        out += format_text("  %zu: %s (%s)\n", i, camera->id().c_str(), model ? model->c_str() : "model unknown");
        const auto config = camera->generateConfiguration({StreamRole::Viewfinder});
        if (!config || config->size() == 0) continue;
        const auto& formats = config->at(0).formats();
        for (const auto& pf : formats.pixelformats()) {
            std::string sizes;
            for (const auto& size : formats.sizes(pf)) sizes += (sizes.empty() ? "" : ", ") + size.toString();
            out += "    " + pf.toString() + ": " + (sizes.empty() ? formats.range(pf).toString() : sizes) + "\n";
        }
    }
    return out;
}
