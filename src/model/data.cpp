#include "softshape/model/data.hpp"

namespace softshape {

Data::Data(const Model& model)
    : nq(model.nq),
      segment_base(static_cast<std::size_t>(model.num_segments), Isometry3::Identity()),
      segment_tip(static_cast<std::size_t>(model.num_segments), Isometry3::Identity()),
      base_angular_velocity(static_cast<std::size_t>(model.num_segments), Vector3::Zero()),
      base_linear_velocity(static_cast<std::size_t>(model.num_segments), Vector3::Zero()),
      tip_angular_velocity(static_cast<std::size_t>(model.num_segments), Vector3::Zero()),
      tip_linear_velocity(static_cast<std::size_t>(model.num_segments), Vector3::Zero()),
      col_w(Matrix3X::Zero(3, model.nq)),
      col_v(Matrix3X::Zero(3, model.nq)),
      col_w_rate(Matrix3X::Zero(3, model.nq)),
      col_v_rate(Matrix3X::Zero(3, model.nq)),
      M(MatrixX::Zero(model.nq, model.nq)),
      C(MatrixX::Zero(model.nq, model.nq)),
      G(VectorX::Zero(model.nq)),
      Kq(VectorX::Zero(model.nq)),
      Dv(VectorX::Zero(model.nq)),
      Cv(VectorX::Zero(model.nq)),
      qdd(VectorX::Zero(model.nq)),
      tau(VectorX::Zero(model.nq)),
      M_factor(MatrixX::Identity(model.nq, model.nq)),
      segment_inertia(Eigen::Matrix<double, 50, Eigen::Dynamic>::Zero(50, model.num_segments)),
      coordinate_terms(Eigen::Matrix<double, 15, Eigen::Dynamic>::Zero(15, model.nq)),
      segment_bias(Eigen::Matrix<double, 12, Eigen::Dynamic>::Zero(12, model.num_segments)),
      rhs(VectorX::Zero(model.nq)),
      q_scratch(VectorX::Zero(model.nq)) {}

bool isConsistent(const Model& model, const Data& data) noexcept {
  return data.nq == model.nq && data.segment_base.size() == model.segments.size() &&
         data.M.rows() == model.nq;
}

}  // namespace softshape
