// An adaptive binary range coder (the carry-less scheme of G. N. N. Martin 1979, "Range encoding",
// with the low/cache carry handling popularised by LZMA) and the integer models built on it.
//
// Why this coder: coefficients are mostly small integers whose statistics differ per level and per
// neighbourhood; adaptive binary models learn them within a few hundred symbols and need no tables
// in the file, which matters for the small coarse levels. docs/benchmarks.md has the measurements
// (section "The coders").
//
// The encoder and decoder live side by side so that they cannot drift apart: every model step is
// one function used by both (through the Coder template parameter).
#pragma once

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace wavelod::detail
{

constexpr int kProbabilityBits = 12;
constexpr uint32_t kProbabilityOne = 1u << kProbabilityBits;
// A model adapts fast while it is new, slowly once it has seen some bits: its first kAdaptSteps
// updates move p by 1/2^kAdaptShiftStart of the way, the next kAdaptSteps by one shift more, and
// so on up to kAdaptShift (the sections are small and start cold, and the levels' contexts are
// many: 1.4-2.5 % fewer bytes than a fixed shift of 4, docs/benchmarks.md).
constexpr int kAdaptShiftStart = 2;
constexpr int kAdaptShift = 5;
constexpr uint16_t kAdaptSteps = 6;
constexpr uint16_t kAdaptRamp = (kAdaptShift - kAdaptShiftStart) * kAdaptSteps;
// p stays within these, so that neither outcome's interval is ever empty, and a decision costs at
// least -log2(4081/4096) bits (asset.cpp's allocation rule counts on it).
constexpr uint16_t kProbabilityMin = 15, kProbabilityMax = 4081;
constexpr uint32_t kTopValue = 1u << 24;

struct BitModel
{
    uint16_t p = kProbabilityOne / 2; // probability of a 0, in 1/4096
    uint16_t updates = 0;             // counted up to kAdaptRamp

    void update(uint32_t bit)
    {
        const int shift = kAdaptShiftStart + updates / kAdaptSteps;
        if (updates < kAdaptRamp)
            ++updates;
        // At least one step, so that long runs reach the bounds whatever the shift.
        if (bit == 0)
            p = uint16_t(std::min<uint32_t>(p + std::max<uint32_t>((kProbabilityOne - p) >> shift, 1),
                                            kProbabilityMax));
        else
            p = uint16_t(std::max<uint32_t>(p - std::max<uint32_t>(p >> shift, 1), kProbabilityMin));
    }
};

class RangeEncoder
{
public:
    explicit RangeEncoder(std::vector<uint8_t>& out) : out_(out), start_(out.size()) {}

    void bit(BitModel& m, uint32_t value)
    {
        const uint32_t bound = (range_ >> kProbabilityBits) * m.p;
        if (value == 0)
        {
            range_ = bound;
            m.update(0);
        }
        else
        {
            low_ += bound;
            range_ -= bound;
            m.update(1);
        }
        while (range_ < kTopValue)
        {
            range_ <<= 8;
            shiftLow();
        }
    }

    // `count` equiprobable bits of `value`, most significant first.
    void direct(uint32_t value, int count)
    {
        for (int i = count - 1; i >= 0; --i)
        {
            range_ >>= 1;
            if ((value >> i) & 1)
                low_ += range_;
            while (range_ < kTopValue)
            {
                range_ <<= 8;
                shiftLow();
            }
        }
    }

    // Ends the stream in few bytes: the value in [low, low + range) with the most trailing zero
    // bits, written without the zero bytes that end it (the decoder reads zeros past the end), and
    // at least one byte in all. (A held-back byte the carry turned to 0 stays: the decoder reads at
    // most 4 zeros past the end.)
    void finish()
    {
        const uint64_t top = low_ + range_; // the interval's end, exclusive
        for (int k = 32; k > 0; --k)
        {
            const uint64_t mask = (uint64_t(1) << k) - 1, value = (low_ + mask) & ~mask;
            if (value < top)
            {
                low_ = value;
                break;
            }
        }
        for (int i = 0; i < 5; ++i)
            shiftLow();
        // The last four bytes written are the value's (the held-back ones come before them).
        const size_t keep = std::max(out_.size() - 4, start_ + 1);
        while (out_.size() > keep && out_.back() == 0)
            out_.pop_back();
    }

private:
    void shiftLow()
    {
        if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0)
        {
            const uint8_t carry = uint8_t(low_ >> 32);
            uint8_t byte = cache_;
            do
            {
                // The first byte is the code value's integer part, always 0: not written.
                if (!first_)
                    out_.push_back(uint8_t(byte + carry));
                assert(!first_ || uint8_t(byte + carry) == 0);
                first_ = false;
                byte = 0xFF;
            } while (--pending_ != 0);
            cache_ = uint8_t(low_ >> 24);
        }
        ++pending_;
        low_ = (low_ & 0x00FFFFFFu) << 8;
    }

    std::vector<uint8_t>& out_;
    size_t start_; // where this stream begins in out_
    bool first_ = true;
    uint64_t low_ = 0;
    uint32_t range_ = 0xFFFFFFFFu;
    uint8_t cache_ = 0;
    uint64_t pending_ = 1;
};

// Never reads outside [data, data + size): past the end it reads zeros and remembers it, so that a
// hostile stream ends in a clean error. A well-formed stream is read to its last byte, and past it
// by at most the zero bytes its encoder left out.
class RangeDecoder
{
public:
    RangeDecoder(const uint8_t* data, size_t size) : data_(data), size_(size)
    {
        for (int i = 0; i < 4; ++i)
            code_ = (code_ << 8) | next();
    }

    uint32_t bit(BitModel& m)
    {
        const uint32_t bound = (range_ >> kProbabilityBits) * m.p;
        uint32_t value;
        if (code_ < bound)
        {
            range_ = bound;
            m.update(0);
            value = 0;
        }
        else
        {
            code_ -= bound;
            range_ -= bound;
            m.update(1);
            value = 1;
        }
        while (range_ < kTopValue)
        {
            range_ <<= 8;
            code_ = (code_ << 8) | next();
        }
        return value;
    }

    uint32_t direct(int count)
    {
        uint32_t value = 0;
        for (int i = 0; i < count; ++i)
        {
            range_ >>= 1;
            uint32_t b = code_ >= range_;
            if (b)
                code_ -= range_;
            value = (value << 1) | b;
            while (range_ < kTopValue)
            {
                range_ <<= 8;
                code_ = (code_ << 8) | next();
            }
        }
        return value;
    }

    // The encoder leaves out the zero bytes that end its last value (RangeEncoder::finish): the
    // decoder may read up to kImpliedZeros past the end. More is a stream that ended early.
    static constexpr size_t kImpliedZeros = 4;
    bool overrun() const { return position_ > size_ + kImpliedZeros; }
    // True when the stream was read to its end (every byte the encoder wrote, and no more than the
    // zeros it left out).
    bool exhausted() const { return position_ >= size_ && position_ <= size_ + kImpliedZeros; }

private:
    uint32_t next()
    {
        uint32_t byte = position_ < size_ ? data_[position_] : 0;
        ++position_;
        return byte;
    }

    const uint8_t* data_;
    size_t size_;
    size_t position_ = 0;
    uint32_t code_ = 0;
    uint32_t range_ = 0xFFFFFFFFu;
};

// Unsigned integers, Elias-gamma shaped: the bit length k of v + 1 in unary (adaptive, one model
// per position), then the k bits below the leading one: the first two adaptive (per k), the rest
// direct. Values up to 2^31 - 2.
struct UIntModel
{
    static constexpr int kMaxLength = 31;
    BitModel length[kMaxLength + 1];
    BitModel high[kMaxLength + 1][3]; // the two bits below the leading one, as a 2-level tree

    void encode(RangeEncoder& rc, uint32_t v)
    {
        const uint32_t x = v + 1;
        int k = 0;
        while ((x >> (k + 1)) != 0)
            ++k;
        for (int i = 0; i < k; ++i)
            rc.bit(length[i], 1);
        if (k < kMaxLength)
            rc.bit(length[k], 0);
        int rest = k;
        if (rest >= 1)
        {
            const uint32_t b1 = (x >> (k - 1)) & 1;
            rc.bit(high[k][0], b1);
            --rest;
            if (rest >= 1)
            {
                rc.bit(high[k][1 + b1], (x >> (k - 2)) & 1);
                --rest;
            }
        }
        if (rest > 0)
            rc.direct(x & ((1u << rest) - 1), rest);
    }

    // Returns false on a length that no encoder writes.
    bool decode(RangeDecoder& rc, uint32_t& v)
    {
        int k = 0;
        while (k < kMaxLength && rc.bit(length[k]))
            ++k;
        if (k >= kMaxLength)
            return false;
        uint32_t x = 1;
        int rest = k;
        if (rest >= 1)
        {
            const uint32_t b1 = rc.bit(high[k][0]);
            x = (x << 1) | b1;
            --rest;
            if (rest >= 1)
            {
                x = (x << 1) | rc.bit(high[k][1 + b1]);
                --rest;
            }
        }
        if (rest > 0)
            x = (x << rest) | rc.direct(rest);
        v = x - 1;
        return true;
    }
};

// Signed integers: a zero flag, a sign, then |v| - 1 as an unsigned.
struct IntModel
{
    BitModel zero, sign;
    UIntModel magnitude;

    void encode(RangeEncoder& rc, int32_t v)
    {
        rc.bit(zero, v != 0);
        if (v == 0)
            return;
        rc.bit(sign, v < 0);
        magnitude.encode(rc, uint32_t(v < 0 ? -int64_t(v) : int64_t(v)) - 1);
    }

    bool decode(RangeDecoder& rc, int32_t& v)
    {
        if (!rc.bit(zero))
        {
            v = 0;
            return true;
        }
        const uint32_t negative = rc.bit(sign);
        uint32_t m;
        if (!magnitude.decode(rc, m) || m >= 0x7FFFFFFFu)
            return false;
        v = negative ? -int32_t(m + 1) : int32_t(m + 1);
        return true;
    }
};

// A symbol in [0, 2^bits) through a binary tree of adaptive models (bits <= 6).
template <int Bits> struct SymbolModel
{
    BitModel tree[1 << Bits];

    void encode(RangeEncoder& rc, uint32_t s)
    {
        uint32_t node = 1;
        for (int i = Bits - 1; i >= 0; --i)
        {
            const uint32_t b = (s >> i) & 1;
            rc.bit(tree[node], b);
            node = (node << 1) | b;
        }
    }

    uint32_t decode(RangeDecoder& rc)
    {
        uint32_t node = 1;
        for (int i = 0; i < Bits; ++i)
            node = (node << 1) | rc.bit(tree[node]);
        return node - (1u << Bits);
    }
};

} // namespace wavelod::detail
