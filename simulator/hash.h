/* The scenes' seeded hashing (layers.c, bricks.c).  Not installed. */
#ifndef COMPSCHED_SIM_HASH_H
#define COMPSCHED_SIM_HASH_H

#include <stdint.h>

/* Seeded hashing: the same bits for a (seed, a, b) whatever the order in
 * which pixels are asked for. */
static inline uint64_t cs__mix64(uint64_t x)
{
	/* splitcs__mix64's finaliser: every input bit reaches every output bit. */
	x ^= x >> 30;
	x *= 0xbf58476d1ce4e5b9u;
	x ^= x >> 27;
	x *= 0x94d049bb133111ebu;
	x ^= x >> 31;
	return x;
}

static inline uint64_t cs__hash3(uint64_t seed, uint64_t a, uint64_t b)
{
	return cs__mix64(cs__mix64(seed ^ 0x9e3779b97f4a7c15u) + a * 0xd1b54a32d192ed03u +
	             b * 0x8cb92ba72f3d8dd7u);
}

/* A uniform float in [0, 1) from 16 bits: exact in float32. */
static inline float cs__u16f(uint64_t h, int k)
{
	return (float)((h >> (16 * k)) & 0xffffu) * (1.0f / 65536.0f);
}

#endif
