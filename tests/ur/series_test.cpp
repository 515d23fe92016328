// The series profile table (ur/series.hpp): each row is consistent with the protocol tables it
// names, and the keys round-trip.

#include "urteleop/ur/series.hpp"

#include <gtest/gtest.h>

namespace urteleop::ur {
namespace {

TEST(SeriesProfile, RowsAgreeWithTheRealtimeLayoutAndTheCycle) {
  for (const SeriesProfile& p : kSeriesProfiles) {
    EXPECT_EQ(&profile_of(p.series), &p);
    EXPECT_EQ(realtime_packet_length(p.realtime_layout), p.realtime_packet_bytes) << p.name;
    EXPECT_DOUBLE_EQ(p.rtde_frequency_hz * p.cycle_s, 1.0) << p.name;
    EXPECT_EQ(parse_series(p.key), p.series);
  }
  EXPECT_FALSE(parse_series("e-series"));
  EXPECT_EQ(series_for(true), ControllerSeries::e_series);
  EXPECT_EQ(series_for(false), ControllerSeries::cb3);
}

TEST(SeriesProfile, TheFactsOfEachSeries) {
  EXPECT_DOUBLE_EQ(profile_of(ControllerSeries::cb3).cycle_s, 0.008);
  EXPECT_EQ(profile_of(ControllerSeries::cb3).realtime_layout, RealtimeLayout::v3_5);
  EXPECT_EQ(profile_of(ControllerSeries::cb3).software.major, 3);
  EXPECT_DOUBLE_EQ(profile_of(ControllerSeries::e_series).cycle_s, 0.002);
  EXPECT_EQ(profile_of(ControllerSeries::e_series).realtime_layout, RealtimeLayout::v5_9);
  EXPECT_EQ(profile_of(ControllerSeries::e_series).software.major, 5);
}

}  // namespace
}  // namespace urteleop::ur
