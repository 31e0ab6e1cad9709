// Checkpoints: the complete state of a run as bytes, so that a run stopped and resumed gives the
// same events, bit for bit, as one that never stopped. Plain little-endian memory images of the
// state arrays (checkpoints are for the same binary on the same kind of machine, like the
// determinism guarantee itself), framed by a magic, a version and a length per field so a
// truncated or foreign file is refused with a clear message instead of being half-read.
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace impulse {

struct CheckpointError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

class CheckpointWriter {
public:
    template <class T>
    void pod(const T& x) {
        static_assert(std::is_trivially_copyable_v<T>);
        raw(&x, sizeof(T));
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        pod(static_cast<std::uint64_t>(v.size()));
        raw(v.data(), v.size() * sizeof(T));
    }
    void str(const std::string& s) {
        pod(static_cast<std::uint64_t>(s.size()));
        raw(s.data(), s.size());
    }
    // A labelled section: the reader checks the label, catching a reader/writer mismatch.
    void section(const char* name) { str(name); }
    const std::string& bytes() const { return out_; }

private:
    void raw(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
    std::string out_;
};

class CheckpointReader {
public:
    explicit CheckpointReader(std::string bytes) : in_(std::move(bytes)) {}
    template <class T>
    void pod(T& x) {
        static_assert(std::is_trivially_copyable_v<T>);
        raw(&x, sizeof(T));
    }
    template <class T>
    void vec(std::vector<T>& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        std::uint64_t n = 0;
        pod(n);
        if (n > (in_.size() - at_) / (sizeof(T) ? sizeof(T) : 1)) throw CheckpointError("checkpoint truncated");
        v.resize(static_cast<std::size_t>(n));
        raw(v.data(), v.size() * sizeof(T));
    }
    std::string str() {
        std::uint64_t n = 0;
        pod(n);
        if (n > in_.size() - at_) throw CheckpointError("checkpoint truncated");
        std::string s(in_.data() + at_, static_cast<std::size_t>(n));
        at_ += static_cast<std::size_t>(n);
        return s;
    }
    void section(const char* name) {
        const std::string got = str();
        if (got != name) throw CheckpointError("checkpoint: expected section '" + std::string(name) + "', found '" + got + "'");
    }
    bool done() const { return at_ == in_.size(); }

private:
    void raw(void* p, std::size_t n) {
        if (n > in_.size() - at_) throw CheckpointError("checkpoint truncated");
        if (n) std::memcpy(p, in_.data() + at_, n);
        at_ += n;
    }
    std::string in_;
    std::size_t at_ = 0;
};

}  // namespace impulse
