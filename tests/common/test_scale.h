#pragma once

// How many episodes or piles a statistical test runs. The sanitizer targets (make test-asan,
// make test-tsan) run 10 to 30 times slower and ask for fewer through the environment; the
// tests then hold the smaller count to bounds that scale with it, never to nothing.
namespace clutterpick::test_scale {

// `normal` times CLUTTERPICK_POMDP_EPISODE_SCALE (a factor in (0, 1]) when it is set, and at
// least `minimum`. A malformed factor aborts the test program with a message.
int PomdpEpisodes(int normal, int minimum = 4);

// CLUTTERPICK_RANDOM_PILES (a count of at least 1) when it is set and below `normal`, else
// `normal`. A malformed count aborts the test program with a message.
int RandomPiles(int normal);

}  // namespace clutterpick::test_scale
