// The shipped estimator configurations, compiled once for every program and test.
#include "efio/estimator/estimator.hpp"

namespace efio::estimator {

template class Estimator<EventsFramesImu>;
template class Estimator<EventsImu>;
template class Estimator<FramesImu>;

}  // namespace efio::estimator
