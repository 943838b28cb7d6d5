#pragma once
// Private to estimator/io (not installed): what the AEDAT 4.0 container (aedat4.cpp) shares with
// the event and IMU readers (aedat4_event_reader.cpp, aedat4_imu_reader.cpp).
#include <string>
#include <string_view>

#include "estimator/io/aedat4.h"

namespace esvio::io::aedat4_internal {

/// The first 40 characters of s with control and non-ASCII bytes as '?', for messages.
std::string printable(std::string_view s);

/// The stream a reader reads: the given id, which must have the type, or (id < 0) the first
/// stream of the type. InputError naming the header ("byte 14") otherwise.
const Aedat4Stream& pickStream(const Aedat4File& f, int id, const std::string& type);

}  // namespace esvio::io::aedat4_internal
