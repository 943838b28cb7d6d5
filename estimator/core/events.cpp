#include "estimator/core/events.h"

namespace esvio::core {

void EventArray::append(const EventArray& o) {
  t.insert(t.end(), o.t.begin(), o.t.end());
  x.insert(x.end(), o.x.begin(), o.x.end());
  y.insert(y.end(), o.y.begin(), o.y.end());
  p.insert(p.end(), o.p.begin(), o.p.end());
}

}  // namespace esvio::core
