// The bounded queue that carries snapshots from the engine thread to a consumer thread (the
// trajectory writer now, the renderer later). The engine never drops a snapshot: when the queue
// is full, push waits, and the waits are counted so the summary can say how often the consumer
// held the engine up.
#pragma once
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace impulse {

template <class T>
class BoundedQueue {
public:
    explicit BoundedQueue(std::size_t capacity) : capacity_(capacity) {}

    // Blocks while full. Returns false if the queue was closed.
    bool push(T item) {
        std::unique_lock<std::mutex> lock(m_);
        if (items_.size() >= capacity_) {
            ++waits_;
            not_full_.wait(lock, [&] { return items_.size() < capacity_ || closed_; });
        }
        if (closed_) return false;
        items_.push_back(std::move(item));
        not_empty_.notify_one();
        return true;
    }

    // Blocks while empty; nullopt once closed and drained.
    std::optional<T> pop() {
        std::unique_lock<std::mutex> lock(m_);
        not_empty_.wait(lock, [&] { return !items_.empty() || closed_; });
        if (items_.empty()) return std::nullopt;
        T item = std::move(items_.front());
        items_.pop_front();
        not_full_.notify_one();
        return item;
    }

    // Never blocks: false (and the item dropped) when full or closed; for recycling buffers,
    // where dropping one only costs a later allocation.
    bool try_push(T item) {
        std::lock_guard<std::mutex> lock(m_);
        if (closed_ || items_.size() >= capacity_) return false;
        items_.push_back(std::move(item));
        not_empty_.notify_one();
        return true;
    }

    // Never blocks: nullopt when empty (for recycling buffers).
    std::optional<T> try_pop() {
        std::lock_guard<std::mutex> lock(m_);
        if (items_.empty()) return std::nullopt;
        T item = std::move(items_.front());
        items_.pop_front();
        not_full_.notify_one();
        return item;
    }

    void close() {
        std::lock_guard<std::mutex> lock(m_);
        closed_ = true;
        not_empty_.notify_all();
        not_full_.notify_all();
    }

    // Opens a closed queue again for a new consumer (a render pipeline restarted after a
    // checkpoint); counts start afresh.
    void reopen() {
        std::lock_guard<std::mutex> lock(m_);
        closed_ = false;
        items_.clear();
        waits_ = 0;
    }

    std::int64_t waits() const {
        std::lock_guard<std::mutex> lock(m_);
        return waits_;
    }

private:
    std::size_t capacity_;
    mutable std::mutex m_;
    std::condition_variable not_full_, not_empty_;
    std::deque<T> items_;
    bool closed_ = false;
    std::int64_t waits_ = 0;
};

}  // namespace impulse
