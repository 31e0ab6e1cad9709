// The event loop, instantiated once per combination of the scene's effects (see engine.cpp):
//   Gravity  - curved flights (else straight lines: no g terms anywhere);
//   Periodic - a periodic box with image shifts (else walls and a sieve, and no wrapping);
//   Reg      - the collapse remedy (TC keeps a last-collision clock per disk; Cutoff compares the
//              normal speed; None does neither);
//   Record   - observers present: one CollisionRecord per collision and a window call every
//              `window` collisions (else nothing is written at all).
// Per event: pop the earliest slot, re-validate, advance the one or two disks involved to the
// event time, apply the rule, predict their next events, record. No virtual calls, no allocation
// (the record buffer holds a window and is allocated with the engine), no I/O.
#pragma once
#include <array>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <cmath>
#include <sstream>

#include "check.h"
#include "collide.h"
#include "engine.h"
#include "predict.h"

namespace impulse {

template <bool G, bool P, Regularise R, bool Rec>
struct LoopConfig {
    static constexpr bool Gravity = G;
    static constexpr bool Periodic = P;
    static constexpr Regularise Reg = R;
    static constexpr bool Record = Rec;
};

template <class Config>
class EventLoop {
    static constexpr bool Gravity = Config::Gravity;
    static constexpr bool Periodic = Config::Periodic;
    static constexpr Regularise Reg = Config::Reg;
    static constexpr bool Record = Config::Record;

public:
    explicit EventLoop(Engine& e)
        : e_(e),
          g_(Gravity ? e.p_.gravity : Vec2(0, 0)),
          g_max_(std::max(std::abs(g_.x()), std::abs(g_.y()))),
          period_(e.cells_.extent()) {
        const int nx = e.cells_.nx();
        block_ = {0, -nx - 1, -nx, -nx + 1, -1, 1, nx - 1, nx, nx + 1};
    }

    // Predict every disk's next event from scratch (start, and after any outside change).
    void predict_all() {
        for (std::uint32_t i = 0; i < e_.disk_.size(); ++i)
            if (e_.disk_[i].cell >= 0) predict_full(i);
    }

    void run(std::int64_t collisions, const std::vector<Observer*>& observers) {
        Engine& e = e_;
        const std::int64_t target = e.collisions_done_ + collisions;
        double window_begin = e.time();
        std::int64_t idle = 0;  // events since the last collision
        while (e.collisions_done_ < target) {
            if (++idle > e.p_.idle_events) {
                std::ostringstream os;
                os << "no collision in the last " << e.p_.idle_events << " events (cell crossings only) up to t = "
                   << e.time() << ": the disks no longer meet (in a periodic box, for instance, groups moving in "
                      "parallel lanes), so the run cannot reach its collisions";
                throw StallError(os.str());
            }
            const std::uint32_t i = e.queue_.top();
            const double t = e.queue_.key(i);
            if (!(t < kInf)) {
                std::ostringstream os;
                os << "no further events at t = " << e.time()
                   << ": every disk is at rest or moving apart for ever";
                throw StallError(os.str());
            }
            if (t > e.now_) {
                e.stall_run_events_ = 0;
            } else if (++e.stall_run_events_ >= e.p_.stall_events) {
                std::ostringstream os;
                os << "simulated time stopped advancing at t = " << e.time() << " (event "
                   << e.collisions_done_ << ", disk " << i << ")";
                // The case met in practice: a disk pressed onto a wall by gravity with a normal
                // speed below what the clock resolves (~1e-16 at t ~ 5) meets the wall again at
                // the same instant, for ever. A resting state on walls is not implemented; a
                // larger t_c keeps such disks bouncing at speeds of order g t_c.
                if (e.pending_[i].kind == EventKind::Wall && e.pending_[i].t_coll <= e.pending_[i].t_cell)
                    os << ": it has come to rest on wall " << e.pending_[i].partner
                       << " below the clock's resolution; a larger physics.tc (e.g. 1e-4) keeps it bouncing";
                throw StallError(os.str());
            }
            e.now_ = t;
            PendingEvent& pe = e.pending_[i];
            if (pe.t_cell <= pe.t_coll) {
                cross_cell(i);
                continue;
            }
            bool collided = false;
            switch (pe.kind) {
                case EventKind::Disk: {
                    const std::uint32_t j = pe.partner;
                    if (e.disk_[j].count != pe.partner_count) {
                        ++e.counts_.stale;
                        predict_full(i);
                        break;
                    }
                    collided = collide_pair(i, j);
                    break;
                }
                case EventKind::Wall:
                    collided = collide_with_wall(i, pe.partner);
                    break;
                case EventKind::Inject:
                    if constexpr (!Periodic) inject(i);
                    break;
                case EventKind::None:
                    IMPULSE_CHECK_OP(static_cast<int>(pe.kind), !=, static_cast<int>(EventKind::None));
                    break;
            }
            if (!collided) continue;

            ++e.collisions_done_;
            idle = 0;
            // A full window goes to the observers before anything below can throw, so a run
            // stopped by a stall never leaves a full buffer behind.
            if constexpr (Record) {
                if (static_cast<std::int64_t>(e.records_used_) >= e.p_.window) {
                    flush(observers, window_begin);
                }
            }
            {
                // Collapse or Zeno: the last `stall_block` collisions span a vanishing time.
                double& oldest = e.stall_ring_[e.collisions_done_ % e.stall_ring_.size()];
                if (e.collisions_done_ > static_cast<std::int64_t>(e.stall_ring_.size()) &&
                    e.now_ - oldest < e.p_.stall_span) {
                    std::ostringstream os;
                    os << "inelastic collapse: " << e.stall_ring_.size()
                       << " collisions within " << (e.now_ - oldest) << " time units at t = "
                       << e.time() << " (event " << e.collisions_done_ << ", disk " << i
                       << "); use physics.regularise = \"tc\" or \"cutoff\"";
                    throw StallError(os.str());
                }
                oldest = e.now_;
            }
            if (e.now_ > e.p_.rebase_after) rebase();
        }
        if constexpr (Record) {
            if (e.records_used_ != 0) flush(observers, window_begin);
        }
    }

private:
    // --- state at the current time -------------------------------------------------------------
    // Flattened: GCC otherwise keeps flight_position out of line here (collide_pair's and
    // cross_cell's calls, about five per collision in the hopper).
    [[gnu::flatten]] void advance(std::uint32_t i) {
        DiskState& d = e_.disk_[i];
        const double dt = e_.now_ - d.t;
        if (dt != 0) {
            if constexpr (Gravity) {
                d.r = flight_position(d.r, d.v, g_, dt);
                d.v = flight_velocity(d.v, g_, dt);
            } else {
                d.r += dt * d.v;
            }
            d.t = e_.now_;
        }
    }

    // --- prediction ----------------------------------------------------------------------------
    // The best collision candidate found so far, as a time from now, kept in registers while the
    // neighbour cells are scanned and written back to the disk's PendingEvent once.
    struct Candidate {
        double tau;
        std::uint32_t partner, partner_count;
        EventKind kind;
    };

    void predict_full(std::uint32_t i) {
        advance(i);
        Candidate best{kInf, 0, 0, EventKind::None};
        const int c = e_.disk_[i].cell;
        const int cx = e_.cells_.cx(c), cy = e_.cells_.cy(c);
        // Own cell first: the likeliest partners give a tight bound early (predict.h).
        if (e_.cells_.interior(cx, cy)) {
            scan_block(i, c, block_.data(), 9, best);
        } else if constexpr (!Periodic) {
            int offsets[9];
            scan_block(i, c, offsets, clip_to_grid(cx, cy, kBlockSteps, 9, offsets), best);
        } else {
            scan_cells(i, cx, cx, cy, cy, best);
            scan_cells(i, cx - 1, cx + 1, cy - 1, cy - 1, best);
            scan_cells(i, cx - 1, cx - 1, cy, cy, best);
            scan_cells(i, cx + 1, cx + 1, cy, cy, best);
            scan_cells(i, cx - 1, cx + 1, cy + 1, cy + 1, best);
        }
        if constexpr (!Periodic) scan_walls(i, c, best);
        store(i, best);
        cell_crossing(i, best.tau);
        schedule(i);
    }

    void store(std::uint32_t i, const Candidate& best) {
        PendingEvent& pe = e_.pending_[i];
        pe.t_coll = e_.now_ + best.tau;
        pe.kind = best.kind;
        pe.partner = best.partner;
        pe.partner_count = best.partner_count;
    }

    void schedule(std::uint32_t i) {
        const PendingEvent& pe = e_.pending_[i];
        e_.queue_.set(i, pe.t_cell < pe.t_coll ? pe.t_cell : pe.t_coll);
    }

    // Disk j (state b) as the partner of a disk at ra with velocity va, both at time `now`: j is
    // brought to now and the pair's contact time replaces the best so far only if strictly
    // sooner. Both neighbour scans evaluate every pair here, so the arithmetic, and with it the
    // tie-breaking, is the same on either path. Forced inline: it is the innermost loop body.
    // `factor` is bound_factor(best.tau), kept up to date with best (predict.h).
    [[gnu::always_inline]] static void consider_pair(const DiskState& b, std::uint32_t j, const Vec2& ra,
                                                     const Vec2& va, const Vec2& g, double now,
                                                     double sigma2, Candidate& best, double& factor) {
        const double dt = now - b.t;
        Vec2 rb, vb;
        if constexpr (Gravity) {
            rb = flight_position(b.r, b.v, g, dt);
            vb = flight_velocity(b.v, g, dt);
        } else {
            rb = b.r + dt * b.v;
            vb = b.v;
        }
        take_if_sooner(predict_disk_disk_factor(ra - rb, va - vb, sigma2, factor), j, b.count, best, factor);
    }

    // Partner j (with its counter) at contact time tau replaces the best only if strictly sooner,
    // and the bound factor follows the best.
    [[gnu::always_inline]] static void take_if_sooner(double tau, std::uint32_t j, std::uint32_t count, Candidate& best,
                                                      double& factor) {
        if (tau < best.tau) {
            best = {tau, j, count, EventKind::Disk};
            factor = bound_factor(tau);
        }
    }

    // The cells at `offsets` (n of them) from `cell`, all inside the grid (cell is interior, so no
    // neighbour is clipped or wrapped), as partners of disk i, which is at the current time: the
    // fast path of the neighbour scan, one pass where scan_cells needs a call per row with its
    // clipping or wrapping, and the grid's arrays, the clock and the best so far held in
    // registers across all the cells. The offsets list the cells in scan_cells' order and each
    // list is walked in the same order, with the same arithmetic per pair, so ties between equal
    // times (broken by scan order: only a strictly sooner candidate replaces the best) go the
    // same way on either path and the event sequence is the same bit for bit.
    void scan_block(std::uint32_t i, int cell, const int* offsets, int n, Candidate& best_out) {
        const std::int32_t* head = e_.cells_.heads();
        const std::int32_t* next = e_.cells_.nexts();
        const DiskState* disk = e_.disk_.data();
        const Vec2 ra = disk[i].r, va = disk[i].v, g = g_;
        const double now = e_.now_, sigma2 = e_.p_.sigma2;
        Candidate best = best_out;  // a local copy stays in registers; a reference is reloaded after every store
        double factor = bound_factor(best.tau);
#if defined(__SSE2__)
        // Partners are taken two at a time, in scan order (consider_two); an odd one left at
        // the end goes alone.
        const TwoWide w(ra, va, g, now, sigma2);
        std::int32_t held = -1;
        for (int k = 0; k < n; ++k) {
            for (std::int32_t j = head[cell + offsets[k]]; j >= 0; j = next[j]) {
                if (static_cast<std::uint32_t>(j) == i) continue;
                if (held < 0) {
                    held = j;
                    continue;
                }
                consider_two(disk[held], static_cast<std::uint32_t>(held), disk[j], static_cast<std::uint32_t>(j), w,
                             best, factor);
                held = -1;
            }
        }
        if (held >= 0) consider_pair(disk[held], static_cast<std::uint32_t>(held), ra, va, g, now, sigma2, best, factor);
#else
        for (int k = 0; k < n; ++k) {
            for (std::int32_t j = head[cell + offsets[k]]; j >= 0; j = next[j]) {
                if (static_cast<std::uint32_t>(j) == i) continue;
                consider_pair(disk[j], static_cast<std::uint32_t>(j), ra, va, g, now, sigma2, best, factor);
            }
        }
#endif
        best_out = best;
    }

#if defined(__SSE2__)
    // Disk i's state, the clock and the constants, each broadcast to both lanes.
    struct TwoWide {
        __m128d rx, ry, vx, vy, gx, gy, now, sigma2;
        TwoWide(const Vec2& ra, const Vec2& va, const Vec2& g, double t, double s2)
            : rx(_mm_set1_pd(ra.x())), ry(_mm_set1_pd(ra.y())), vx(_mm_set1_pd(va.x())),
              vy(_mm_set1_pd(va.y())), gx(_mm_set1_pd(g.x())), gy(_mm_set1_pd(g.y())),
              now(_mm_set1_pd(t)), sigma2(_mm_set1_pd(s2)) {}
    };

    // consider_pair for two partners at once, one per SSE2 lane (p then q). Each lane performs
    // the very operations consider_pair performs, in the same order (the flight as
    // flight_position/flight_velocity write it, the dot products as lane x plus lane y, the
    // three rejections of predict_disk_disk_factor), so every value is bit-identical to it;
    // only the shuffles are new. The lanes are then taken in order, p before q, each replacing
    // the best only if strictly sooner: the outcome, ties included, is consider_pair(p) then
    // consider_pair(q). Lane q's rejection was decided against the bound before p, which can
    // only be looser, and a lane not rejected is still compared with the best in full.
    // Measured: in the hopper 82% of pairs are rejected, and two lanes usually go together.
    [[gnu::always_inline]] static void consider_two(const DiskState& p, std::uint32_t jp, const DiskState& q,
                                                    std::uint32_t jq, const TwoWide& w, Candidate& best,
                                                    double& factor) {
        const __m128d rp = _mm_loadu_pd(p.r.data()), rq = _mm_loadu_pd(q.r.data());
        const __m128d vp = _mm_loadu_pd(p.v.data()), vq = _mm_loadu_pd(q.v.data());
        __m128d x = _mm_unpacklo_pd(rp, rq), y = _mm_unpackhi_pd(rp, rq);
        __m128d vx = _mm_unpacklo_pd(vp, vq), vy = _mm_unpackhi_pd(vp, vq);
        const __m128d dt = _mm_sub_pd(w.now, _mm_set_pd(q.t, p.t));
        if constexpr (Gravity) {
            const __m128d half = _mm_mul_pd(_mm_set1_pd(0.5), dt);
            x = _mm_add_pd(x, _mm_mul_pd(dt, _mm_add_pd(vx, _mm_mul_pd(half, w.gx))));
            y = _mm_add_pd(y, _mm_mul_pd(dt, _mm_add_pd(vy, _mm_mul_pd(half, w.gy))));
            vx = _mm_add_pd(vx, _mm_mul_pd(dt, w.gx));
            vy = _mm_add_pd(vy, _mm_mul_pd(dt, w.gy));
        } else {
            x = _mm_add_pd(x, _mm_mul_pd(dt, vx));
            y = _mm_add_pd(y, _mm_mul_pd(dt, vy));
        }
        const __m128d drx = _mm_sub_pd(w.rx, x), dry = _mm_sub_pd(w.ry, y);
        const __m128d dvx = _mm_sub_pd(w.vx, vx), dvy = _mm_sub_pd(w.vy, vy);
        const __m128d b = _mm_add_pd(_mm_mul_pd(drx, dvx), _mm_mul_pd(dry, dvy));
        const __m128d c = _mm_sub_pd(_mm_add_pd(_mm_mul_pd(drx, drx), _mm_mul_pd(dry, dry)), w.sigma2);
        const __m128d a = _mm_add_pd(_mm_mul_pd(dvx, dvx), _mm_mul_pd(dvy, dvy));
        const __m128d disc = _mm_sub_pd(_mm_mul_pd(b, b), _mm_mul_pd(a, c));
        const __m128d zero = _mm_setzero_pd();
        const __m128d receding = _mm_cmpge_pd(b, zero);
        const __m128d too_late = _mm_and_pd(_mm_cmpgt_pd(c, zero), _mm_cmpge_pd(c, _mm_mul_pd(b, _mm_set1_pd(factor))));
        const __m128d miss = _mm_cmple_pd(disc, zero);
        const int rejected = _mm_movemask_pd(_mm_or_pd(_mm_or_pd(receding, too_late), miss));
        if (rejected == 3) return;
        if (!(rejected & 1))
            take_if_sooner(contact_root(_mm_cvtsd_f64(b), _mm_cvtsd_f64(c), _mm_cvtsd_f64(disc)), jp, p.count, best,
                           factor);
        if (!(rejected & 2))
            take_if_sooner(contact_root(_mm_cvtsd_f64(_mm_unpackhi_pd(b, b)), _mm_cvtsd_f64(_mm_unpackhi_pd(c, c)),
                                        _mm_cvtsd_f64(_mm_unpackhi_pd(disc, disc))),
                           jq, q.count, best, factor);
    }
#endif

    // The steps (dx, dy) from cell (x, y) that stay on the grid, written to `offsets` as index
    // offsets in the order given; returns how many. An edge cell of a grid with walls then takes
    // the same single pass as an interior one (scan_block), over its clipped block: the cells
    // left out are the ones scan_cells' clipping leaves out, and the order is the same.
    int clip_to_grid(int x, int y, const int (*steps)[2], int n, int* offsets) const {
        const CellGrid& cg = e_.cells_;
        int kept = 0;
        for (int k = 0; k < n; ++k) {
            const int xx = x + steps[k][0], yy = y + steps[k][1];
            if (xx >= 0 && yy >= 0 && xx < cg.nx() && yy < cg.ny())
                offsets[kept++] = steps[k][1] * cg.nx() + steps[k][0];
        }
        return kept;
    }

    // Disks of the cells [x0, x1] x [y0, y1] (wrapped in a periodic box, clipped otherwise) as
    // partners of disk i, which is at the current time. One call per row or block keeps disk
    // i's state and the clock in registers across the cells.
    void scan_cells(std::uint32_t i, int x0, int x1, int y0, int y1, Candidate& best) {
        const CellGrid& cg = e_.cells_;
        if constexpr (!Periodic) {
            x0 = std::max(x0, 0);
            x1 = std::min(x1, cg.nx() - 1);
            y0 = std::max(y0, 0);
            y1 = std::min(y1, cg.ny() - 1);
        }
        const DiskState& a = e_.disk_[i];
        const Vec2 va = a.v;
        const double now = e_.now_, sigma2 = e_.p_.sigma2;
        double factor = bound_factor(best.tau);
        for (int y = y0; y <= y1; ++y) {
            int yy = y;
            double shift_y = 0;
            if constexpr (Periodic) {
                if (yy < 0) { yy += cg.ny(); shift_y = -period_.y(); }
                else if (yy >= cg.ny()) { yy -= cg.ny(); shift_y = period_.y(); }
            }
            for (int x = x0; x <= x1; ++x) {
                int xx = x;
                Vec2 ra = a.r;
                if constexpr (Periodic) {  // the image of i next to this cell
                    double shift_x = 0;
                    if (xx < 0) { xx += cg.nx(); shift_x = -period_.x(); }
                    else if (xx >= cg.nx()) { xx -= cg.nx(); shift_x = period_.x(); }
                    ra -= Vec2(shift_x, shift_y);
                }
                for (int j = cg.head(cg.index(xx, yy)); j >= 0; j = cg.next(j)) {
                    if (static_cast<std::uint32_t>(j) == i) continue;
                    consider_pair(e_.disk_[j], static_cast<std::uint32_t>(j), ra, va, g_, now, sigma2, best, factor);
                }
            }
        }
    }

    // Flattened like cell_crossing: predict_gap_closing and the flight of the contact point are
    // otherwise calls of their own on every prediction near a wall.
    [[gnu::flatten]] void scan_walls(std::uint32_t i, int cell, Candidate& best) {
        const DiskState& d = e_.disk_[i];
        const auto& walls = e_.geometry_.walls;
        for (const std::uint16_t* w = e_.cells_.walls_begin(cell); w != e_.cells_.walls_end(cell); ++w) {
            const Wall& wall = walls[*w];
            const double h0 = wall_distance(wall, d.r) - e_.p_.radius;
            const double h1 = wall.normal.dot(d.v);
            const double h2 = Gravity ? wall.normal.dot(g_) : 0.0;
            const double tau = predict_gap_closing(h0, h1, h2);
            if (!(tau < best.tau)) continue;
            // The contact point must lie on the segment. The domain is convex, so a contact off
            // the segment is always preceded by one with the neighbouring wall; the tolerance of
            // half a radius only keeps roundoff at a corner from rejecting a real contact.
            Vec2 rc;
            if constexpr (Gravity) rc = flight_position(d.r, d.v, g_, tau);
            else rc = d.r + tau * d.v;
            const double s = wall.tangent.dot(rc - wall.p0);
            const double tol = 0.5 * e_.p_.radius;
            if (s < -tol || s > wall.length + tol) continue;
            best = {tau, *w, 0, EventKind::Wall};
        }
    }

    // Time to leave the current cell, and through which face, for a disk whose next collision
    // candidate is `tau_coll` from now. Along an axis without acceleration only the face the disk
    // moves towards can be reached (one division); along an axis with acceleration both faces
    // are tried. Flattened: GCC otherwise keeps predict_gap_closing out of line here, a call per
    // face on every prediction.
    //
    // Skipped when the disk cannot reach any face before its collision candidate: the crossing
    // then never becomes the disk's next event, because every way that event can end (a
    // collision, a stale or grazing candidate, a sieve exit) predicts the disk again. In the
    // hopper's dense pile that is 86% of the predictions (the disks barely move between
    // collisions). Only under gravity: a straight flight's crossing is one division an axis,
    // no dearer than the test (box N = 4096: +4% instructions with it).
    // The test bounds the displacement along either axis by max|v| tau + max|g| tau^2 / 2 and
    // asks it to stay below the nearest face by a relative 1e-9, far more than the rounding of
    // the exact crossing time, so a skipped crossing is one the exact computation would have put
    // after the candidate: the event sequence is the same bit for bit.
    [[gnu::flatten]] void cell_crossing(std::uint32_t i, double tau_coll) {
        const DiskState& d = e_.disk_[i];
        const CellGrid& cg = e_.cells_;
        const Vec2 lo = cg.cell_lo(d.cell);
        const Vec2 hi = lo + cg.side();
        PendingEvent& pe = e_.pending_[i];
        if (Gravity && tau_coll < kInf) {
            const double gap = std::min(std::min(d.r.x() - lo.x(), hi.x() - d.r.x()),
                                        std::min(d.r.y() - lo.y(), hi.y() - d.r.y()));
            const double speed = std::max(std::abs(d.v.x()), std::abs(d.v.y()));
            const double reach = tau_coll * (speed + 0.5 * g_max_ * tau_coll);
            if (reach < gap * (1 - 1e-9)) {
                pe.t_cell = kInf;
                pe.cell_dx = pe.cell_dy = 0;
                return;
            }
        }
        double best = kInf;
        std::int8_t fx = 0, fy = 0;
        auto axis = [&](double x, double v, double a, double lo_x, double hi_x, std::int8_t dx,
                        std::int8_t dy) {
            if (a == 0) {  // straight line along this axis: only the face ahead, if moving
                double tau = kInf;
                if (v < 0) tau = std::max(0.0, (lo_x - x) / v);
                else if (v > 0) tau = std::max(0.0, (hi_x - x) / v);
                if (tau < best) { best = tau; fx = static_cast<std::int8_t>(dx * (v < 0 ? -1 : 1)); fy = static_cast<std::int8_t>(dy * (v < 0 ? -1 : 1)); }
                return;
            }
            const double t_lo = predict_gap_closing(x - lo_x, v, a);
            if (t_lo < best) { best = t_lo; fx = static_cast<std::int8_t>(-dx); fy = static_cast<std::int8_t>(-dy); }
            const double t_hi = predict_gap_closing(hi_x - x, -v, -a);
            if (t_hi < best) { best = t_hi; fx = dx; fy = dy; }
        };
        const double gx = Gravity ? g_.x() : 0.0, gy = Gravity ? g_.y() : 0.0;
        axis(d.r.x(), d.v.x(), gx, lo.x(), hi.x(), 1, 0);
        axis(d.r.y(), d.v.y(), gy, lo.y(), hi.y(), 0, 1);
        pe.t_cell = e_.now_ + best;
        pe.cell_dx = fx;
        pe.cell_dy = fy;
    }

    void cross_cell(std::uint32_t i) {
        ++e_.counts_.cell;
        advance(i);
        DiskState& d = e_.disk_[i];
        PendingEvent& pe = e_.pending_[i];
        CellGrid& cg = e_.cells_;
        int x = cg.cx(d.cell) + pe.cell_dx, y = cg.cy(d.cell) + pe.cell_dy;
        if constexpr (Periodic) {
            const Vec2& L = period_;
            if (x < 0) { x += cg.nx(); d.r.x() += L.x(); }
            else if (x >= cg.nx()) { x -= cg.nx(); d.r.x() -= L.x(); }
            if (y < 0) { y += cg.ny(); d.r.y() += L.y(); }
            else if (y >= cg.ny()) { y -= cg.ny(); d.r.y() -= L.y(); }
        } else if (x < 0 || x >= cg.nx() || y < 0 || y >= cg.ny()) {
            std::ostringstream os;
            os.precision(17);
            os << "disk " << i << " left the domain at t = " << e_.time() << " (r = " << d.r.x()
               << ", " << d.r.y() << ")";
            throw InvariantError(os.str());
        }
        const int dx = pe.cell_dx, dy = pe.cell_dy;
        const int cell = cg.index(x, y);
        cg.remove(static_cast<int>(i), d.cell);
        cg.insert(static_cast<int>(i), cell);
        d.cell = cell;
        // The kept collision candidate is still right unless its partner has collided since.
        if (pe.kind == EventKind::Disk && e_.disk_[pe.partner].count != pe.partner_count) {
            predict_full(i);
            return;
        }
        // Only the strip of cells that just became adjacent can hold new partners.
        Candidate best{pe.t_coll - e_.now_, pe.partner, pe.partner_count, pe.kind};
        if (cg.interior(x, y)) {
            const int nx = cg.nx();
            if (dx != 0) {
                const int strip[3] = {dx - nx, dx, dx + nx};
                scan_block(i, cell, strip, 3, best);
            }
            if (dy != 0) {
                const int strip[3] = {dy * nx - 1, dy * nx, dy * nx + 1};
                scan_block(i, cell, strip, 3, best);
            }
        } else if constexpr (!Periodic) {
            int offsets[3];
            if (dx != 0) {
                const int steps[3][2] = {{dx, -1}, {dx, 0}, {dx, 1}};
                scan_block(i, cell, offsets, clip_to_grid(x, y, steps, 3, offsets), best);
            }
            if (dy != 0) {
                const int steps[3][2] = {{-1, dy}, {0, dy}, {1, dy}};
                scan_block(i, cell, offsets, clip_to_grid(x, y, steps, 3, offsets), best);
            }
        } else {
            if (dx != 0) scan_cells(i, x + dx, x + dx, y - 1, y + 1, best);
            if (dy != 0) scan_cells(i, x - 1, x + 1, y + dy, y + dy, best);
        }
        if constexpr (!Periodic) scan_walls(i, cell, best);
        store(i, best);
        cell_crossing(i, best.tau);
        schedule(i);
    }

    // --- collision rules -----------------------------------------------------------------------
    void note_overlap(double overlap, std::uint32_t i) {
        if (overlap > e_.max_overlap_) {
            e_.max_overlap_ = overlap;
            if (overlap > 1e-6 * e_.p_.sigma) {
                std::ostringstream os;
                os << "overlap of " << overlap << " d at disk " << i << ", t = " << e_.time()
                   << " (event " << e_.collisions_done_ << ")";
                throw InvariantError(os.str());
            }
        }
    }

    [[noreturn]] void non_finite(std::uint32_t i, std::uint32_t partner) {
        std::ostringstream os;
        os << "non-finite state at disk " << i << " (partner " << partner << "), t = " << e_.time()
           << " (event " << e_.collisions_done_ << ")";
        throw InvariantError(os.str());
    }

    bool collide_pair(std::uint32_t i, std::uint32_t j) {
        advance(i);
        advance(j);
        DiskState& a = e_.disk_[i];
        DiskState& b = e_.disk_[j];
        Vec2 dr = a.r - b.r;
        if constexpr (Periodic) {
            dr.x() -= period_.x() * std::nearbyint(dr.x() / period_.x());
            dr.y() -= period_.y() * std::nearbyint(dr.y() / period_.y());
        }
        const double dist = dr.norm();
        const Vec2 n = dr / dist;
        const double gn = (a.v - b.v).dot(n);
        if (!(gn < 0)) {  // re-validation: roundoff turned a grazing approach into a separation
            ++e_.counts_.graze;
            predict_full(i);
            return false;
        }
        note_overlap(e_.p_.sigma - dist, i);
        double e = e_.p_.restitution;
        bool regularised = false;
        if constexpr (Reg == Regularise::TC) {
            if (tc_elastic(e_.now_, e_.t_last_[i], e_.t_last_[j], e_.p_.tc)) {
                regularised = e < 1;
                e = 1;
            }
            e_.t_last_[i] = e_.t_last_[j] = e_.now_;
        } else if constexpr (Reg == Regularise::Cutoff) {
            if (-gn < e_.p_.v_cutoff) {
                regularised = e < 1;
                e = 1;
            }
        }
        const double impulse = collide_disks(a.v, b.v, n, gn, e, e_.p_.mass);
        if (!std::isfinite(impulse)) non_finite(i, j);
        ++a.count;
        ++b.count;
        ++e_.counts_.disk;
        e_.counts_.regularised += regularised;
        predict_full(i);
        predict_full(j);
        record(i, j, CollisionKind::Disk, regularised, impulse, -gn);
        return true;
    }

    bool collide_with_wall(std::uint32_t i, std::uint32_t w) {
        advance(i);
        DiskState& d = e_.disk_[i];
        const Wall& wall = e_.geometry_.walls[w];
        const double vn = d.v.dot(wall.normal);
        if (!(vn < 0)) {
            ++e_.counts_.graze;
            predict_full(i);
            return false;
        }
        const double h = wall_distance(wall, d.r) - e_.p_.radius;
        note_overlap(-h, i);
        // Remove a roundoff overlap so it cannot accumulate over many bounces (<= 1e-6 d by the
        // watchdog above, ~1e-15 d in practice).
        if (h < 0) d.r -= h * wall.normal;

        CollisionKind kind = CollisionKind::Wall;
        double e = wall.restitution, beta = wall.tangential;
        if (wall.kind == WallKind::Sieve) {
            const double p = e_.p_.sieve_reflect;
            const bool reflect = p >= 1 || (p > 0 && e_.rng_.uniform() < p);
            if (!reflect) {
                ++e_.counts_.sieve_exit;
                ++d.count;
                record(i, w, CollisionKind::SieveExit, false, 0.0, -vn);
                if constexpr (!Periodic) {
                    e_.cells_.remove(static_cast<int>(i), d.cell);
                    d.cell = -1;
                    inject(i);
                }
                return true;
            }
            kind = CollisionKind::SieveReflect;
        }
        bool regularised = false;
        // The remedy makes the normal direction elastic only. Collapse and Zeno come from the
        // decay of normal speeds; tangential friction is kept, so a disk micro-bouncing on a
        // funnel wall still loses its sliding speed as the unregularised physics says. (Making
        // beta = 1 too leaves a disk in a V corner sliding for ever with ~1e-3 of energy.)
        if constexpr (Reg == Regularise::TC) {
            if (e_.now_ - e_.t_last_[i] < e_.p_.tc) {
                regularised = e < 1;
                e = 1;
            }
            e_.t_last_[i] = e_.now_;
        } else if constexpr (Reg == Regularise::Cutoff) {
            if (-vn < e_.p_.v_cutoff) {
                regularised = e < 1;
                e = 1;
            }
        }
        const double impulse = collide_wall(d.v, wall.normal, wall.tangent, e, beta, e_.p_.mass);
        if (!std::isfinite(impulse)) non_finite(i, w);
        ++d.count;
        if (kind == CollisionKind::Wall) ++e_.counts_.wall;
        else ++e_.counts_.sieve_reflect;
        e_.counts_.regularised += regularised;
        predict_full(i);
        record(i, w, kind, regularised, impulse, -vn);
        return true;
    }

    // Re-injection at the top (docs/physics.md §2): up to 100 random places on the injection line;
    // if all overlap a disk, try again 0.1 time units later. The disk count never changes.
    void inject(std::uint32_t i) {
        DiskState& d = e_.disk_[i];
        const Geometry& geo = e_.geometry_;
        const double sigma2 = e_.p_.sigma2 * (1 + 1e-9) * (1 + 1e-9);
        const Vec2 v_in = e_.p_.inject_velocity == InjectVelocity::Exit ? Vec2(0, d.v.y()) : Vec2(0, 0);
        const CellGrid& cg = e_.cells_;
        for (int attempt = 0; attempt < 100; ++attempt) {
            const double span = (geo.inject_x_hi - geo.inject_x_lo) * (1 - 1e-9);
            const Vec2 r(geo.inject_x_lo + span * e_.rng_.uniform(), geo.inject_y);
            const int c = cg.locate(r);
            bool free = true;
            for (int dy = -1; dy <= 1 && free; ++dy)
                for (int dx = -1; dx <= 1 && free; ++dx) {
                    const int x = cg.cx(c) + dx, y = cg.cy(c) + dy;
                    if (x < 0 || x >= cg.nx() || y < 0 || y >= cg.ny()) continue;
                    for (int j = cg.head(cg.index(x, y)); j >= 0 && free; j = cg.next(j)) {
                        const DiskState& b = e_.disk_[j];
                        const Vec2 rb = flight_position(b.r, b.v, g_, e_.now_ - b.t);
                        free = (r - rb).squaredNorm() >= sigma2;
                    }
                }
            if (!free) continue;
            d.r = r;
            d.v = v_in;
            d.t = e_.now_;
            d.cell = c;
            e_.cells_.insert(static_cast<int>(i), c);
            if constexpr (Reg == Regularise::TC) e_.t_last_[i] = -kInf;
            ++e_.counts_.injection;
            predict_full(i);
            return;
        }
        ++e_.counts_.inject_retry;
        PendingEvent& pe = e_.pending_[i];
        pe.t_coll = e_.now_ + 0.1;
        pe.t_cell = kInf;
        pe.kind = EventKind::Inject;
        schedule(i);
    }

    // --- bookkeeping ---------------------------------------------------------------------------
    void record(std::uint32_t i, std::uint32_t j, CollisionKind kind, bool regularised,
                double impulse, double normal_speed) {
        if constexpr (Record) {
            // One record per collision, and a window is flushed as soon as it is full, so there is
            // always room; checked all the same (a compare per collision, never taken), since a
            // write past the end would corrupt the engine's state silently.
            IMPULSE_CHECK_OP(e_.records_used_, <, e_.records_room_);
            e_.records_[e_.records_used_++] = CollisionRecord{e_.time(), i, j, kind, regularised, impulse, normal_speed};
        }
    }

    void flush(const std::vector<Observer*>& observers, double& window_begin) {
        const auto n = static_cast<std::int64_t>(e_.records_used_);
        const Window w{e_.collisions_done_ - n, window_begin, e_.time(),
                       std::span<const CollisionRecord>(e_.records_.get(), e_.records_used_), e_};
        for (Observer* o : observers) o->on_window(w);
        e_.records_used_ = 0;
        window_begin = e_.time();
    }

    // Shift every clock back by `now` so absolute times stay small (docs/physics.md §1).
    void rebase() {
        const double dt = e_.now_;
        for (auto& d : e_.disk_) d.t -= dt;
        for (auto& t : e_.t_last_) t -= dt;
        for (auto& p : e_.pending_) {
            p.t_coll -= dt;
            p.t_cell -= dt;
        }
        e_.queue_.shift(dt);
        e_.t_offset_ += dt;
        e_.now_ = 0;
        for (auto& t : e_.stall_ring_) t -= dt;
    }

    Engine& e_;
    const Vec2 g_;
    const double g_max_;  // the larger component of |g|: bounds the acceleration along either axis
    const Vec2 period_;  // periodic box side lengths
    // The 3 x 3 block as index offsets from its centre cell, in scan order: own cell (the
    // likeliest partners first give a tight bound early, predict.h), the row below, left,
    // right, the row above.
    std::array<int, 9> block_{};
    // The same block as steps (dx, dy), for edge cells (clip_to_grid).
    static constexpr int kBlockSteps[9][2] = {{0, 0},  {-1, -1}, {0, -1}, {1, -1}, {-1, 0},
                                              {1, 0},  {-1, 1},  {0, 1},  {1, 1}};
};

}  // namespace impulse
