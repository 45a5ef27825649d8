// The Python side's pin.Model, read through Boost.Python: the one translation unit that
// includes it (with the same libboost_python and registry as Pinocchio's own bindings).
// With Pinocchio's BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS, MPL's numeric operators must be
// expanded at the top level before Boost.Python's own preprocessor iterations include
// them (otherwise: "BOOST_PP_ITERATION_02 was not declared").
// clang-format off
#include <boost/mpl/plus.hpp>
#include <boost/mpl/minus.hpp>
#include <boost/mpl/times.hpp>
#include <boost/mpl/divides.hpp>
#include <boost/mpl/modulus.hpp>
#include <boost/mpl/negate.hpp>
#include <boost/mpl/equal_to.hpp>
#include <boost/mpl/not_equal_to.hpp>
#include <boost/mpl/less.hpp>
#include <boost/mpl/greater.hpp>
#include <boost/mpl/less_equal.hpp>
#include <boost/mpl/greater_equal.hpp>
#include <boost/mpl/bitand.hpp>
#include <boost/mpl/bitor.hpp>
#include <boost/mpl/bitxor.hpp>
#include <boost/mpl/shift_left.hpp>
#include <boost/mpl/shift_right.hpp>
// clang-format on
#include <boost/python/extract.hpp>

#include "model.hpp"

#include <pinocchio/algorithm/contact-info.hpp>
#include <pinocchio/algorithm/proximal.hpp>
#include <pinocchio/multibody.hpp>

#include <stdexcept>

namespace ffct::native {

const pinocchio::Model& python_model(PyObject* obj) {
  boost::python::extract<const pinocchio::Model&> model(obj);
  if (!model.check())
    throw std::invalid_argument("expected a pinocchio.Model (the same pin as ffct was built "
                                "against, " FFCT_PINOCCHIO_VERSION ")");
  return model();
}

const pinocchio::RigidConstraintModel& python_constraint(PyObject* obj) {
  boost::python::extract<const pinocchio::RigidConstraintModel&> constraint(obj);
  if (!constraint.check()) throw std::invalid_argument("expected a pinocchio.RigidConstraintModel");
  return constraint();
}

const pinocchio::ProximalSettings& python_proximal_settings(PyObject* obj) {
  boost::python::extract<const pinocchio::ProximalSettings&> settings(obj);
  if (!settings.check()) throw std::invalid_argument("expected a pinocchio.ProximalSettings");
  return settings();
}

}  // namespace ffct::native
