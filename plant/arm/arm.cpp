#include "arm/arm.hpp"

#include "primo/err.h"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

namespace primo::arm {

namespace {

constexpr int kMaxStepContacts = 64;
constexpr double kMaxLinVel = 100;    // m/s, any body
constexpr double kMaxAngVel = 1000;   // rad/s, any body
constexpr double kMaxDistance = 1000; // m from the world origin
constexpr double kMaxGravity = 100;   // m/s^2

void ode_init_once()
{
	static std::once_flag once;
	std::call_once(once, [] { dInitODE2(0); });
	dAllocateODEDataForThread(dAllocateMaskAll); // this thread's collision data
}

void to_ode(const Eigen::Matrix3d &r, dMatrix3 out)
{
	for (int i = 0; i < 3; i++) {
		for (int j = 0; j < 3; j++)
			out[i * 4 + j] = r(i, j);
		out[i * 4 + 3] = 0;
	}
}

Eigen::Matrix3d from_ode(const dReal *r)
{
	Eigen::Matrix3d m;
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			m(i, j) = r[i * 4 + j];
	return m;
}

Eigen::Vector3d v3(const dReal *v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

Eigen::Isometry3d body_pose(dBodyID b)
{
	Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
	t.linear() = from_ode(dBodyGetRotation(b));
	t.translation() = v3(dBodyGetPosition(b));
	return t;
}

void set_body_pose(dBodyID b, const Eigen::Isometry3d &t)
{
	dMatrix3 r;
	to_ode(t.linear(), r);
	dBodySetRotation(b, r);
	dBodySetPosition(b, t.translation().x(), t.translation().y(), t.translation().z());
}

/// xorshift64* with Box-Muller: deterministic on every platform.
struct Rng {
	uint64_t s;
	explicit Rng(uint64_t seed) : s(seed ? seed : 0x9E3779B97F4A7C15ull) {}
	double uniform()
	{
		s ^= s >> 12;
		s ^= s << 25;
		s ^= s >> 27;
		const uint64_t x = s * 2685821657736338717ull;
		return (static_cast<double>(x >> 11) + 0.5) * (1.0 / 9007199254740992.0);
	}
	double gauss()
	{
		const double u1 = uniform(), u2 = uniform();
		return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
	}
};

} // namespace

struct Arm::Impl {
	enum TagKind { kArm, kBox };
	struct Tag {
		TagKind kind;
		int index;
	};
	struct BodyRec {
		dBodyID b;
		int link;        ///< model link (-1 for workpieces)
		double mass;
		Eigen::Matrix3d inertia; ///< body frame
	};
	struct LinkRec {
		int body = -1;   ///< -1: the world (root, or a frame on it)
		Eigen::Isometry3d off = Eigen::Isometry3d::Identity(); ///< link frame in body (or world) frame
	};
	struct JointRec {
		int mj;
		dJointID j;
		int parent_body, child_body;
		Eigen::Vector3d axis_child; ///< in child body frame
		double sign = 1, ref = 0, q = 0, qd = 0;
		bool limited = false;
		double ode_lo = -dInfinity, ode_hi = dInfinity; ///< the stops in ODE's angle
		bool sliding = false;
		double slide_dir = 0;
		double lo = 0, hi = 0, friction = 0, damping = 0, effort = 0, tau = 0;
	};
	struct BoxRec {
		dGeomID g;
		dBodyID b; ///< 0 for a table
		int body = -1;   ///< index into bodies (free workpieces; -1: table, kinematic)
		bool kinematic = false;
		ContactParams c;
		Eigen::Vector3d force = Eigen::Vector3d::Zero();
		bool touched = false; ///< the arm touched it in the last step
	};
	struct Contact {
		const Tag *a, *b;
	};
	struct Snap {
		dReal pos[3], quat[4];
	};
	/// Mass, centre of mass and inertia about it (world frame) of some links.
	struct Part {
		double mass = 0;
		Eigen::Vector3d com = Eigen::Vector3d::Zero();
		Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
	};

	const Model m; ///< a copy: the Arm does not depend on the caller's model
	Scene sc;
	ArmConfig cfg;
	Kinematics kin;
	ArmCounters cnt;
	double t_s = 0;
	Eigen::Isometry3d base = Eigen::Isometry3d::Identity();

	dWorldID world = nullptr;
	dSpaceID space = nullptr;
	dJointGroupID contacts = nullptr;
	dGeomID ray = nullptr;
	std::vector<BodyRec> bodies;   ///< arm bodies first, then workpieces
	size_t n_arm_bodies = 0;
	std::vector<LinkRec> links;
	std::vector<JointRec> joints;  ///< actuated, root first
	std::vector<dGeomID> arm_geoms;
	std::vector<BoxRec> boxes;
	std::vector<Tag> tags;
	std::vector<Snap> snap;
	dJointID ft_j = nullptr;
	int ft_parent_body = -1, ft_link = -1, tool_link = -1;
	dJointFeedback ft_fb{};
	bool ft_valid = false;
	/// F/T joint merged into body ft_body: the wrench from the tool part's
	/// motion over the step (mass, com and inertia in the body frame).
	bool ft_motion = false;
	int ft_body = -1;
	double ft_mass = 0;
	Eigen::Vector3d ft_com_b = Eigen::Vector3d::Zero();
	Eigen::Matrix3d ft_inertia_b = Eigen::Matrix3d::Zero();
	std::vector<char> tool_part;    ///< per link: beyond the F/T joint
	Eigen::Vector3d ft_v0, ft_w0, ft_p0; ///< ft_body before the step
	Eigen::Matrix3d ft_r0;
	Eigen::Vector3d ft_f = Eigen::Vector3d::Zero(), ft_t = Eigen::Vector3d::Zero(); ///< world, about ft_s
	Eigen::Vector3d ft_s = Eigen::Vector3d::Zero();
	Rng ft_rng, dist_rng;

	dContactGeom cg[kSceneMaxContacts];
	dJointFeedback cfb[kMaxStepContacts];
	Contact crec[kMaxStepContacts];
	int ncontacts = 0;
	double h = 1.0 / 8000;
	/// sum over the joints of damping / (a lower bound of the joint's
	/// effective inertia, any configuration): an upper bound of the fastest
	/// viscous decay rate (1/s) of the chain. Explicit damping (one step:
	/// qd -= h M^-1 B qd) is a contraction, it never adds energy, while
	/// h * damping_rate < 1 (< 2 is the limit).
	double damping_rate = 0;

	Impl(const Model &model, const Scene &s, const ArmConfig &c)
	    : m(model), sc(s), cfg(c), kin(model, c.tool_frame), ft_rng(c.ft.seed),
	      dist_rng(c.distance.seed)
	{
	}

	~Impl()
	{
		if (ray)
			dGeomDestroy(ray);
		if (contacts)
			dJointGroupDestroy(contacts);
		if (space)
			dSpaceDestroy(space); // destroys the geoms in it
		if (world)
			dWorldDestroy(world); // destroys bodies and joints
	}

	[[noreturn]] void fail(const std::string &what) const
	{
		throw ParseError(m.source + ": " + what);
	}

	Eigen::Isometry3d link_world(int l) const
	{
		const LinkRec &r = links[static_cast<size_t>(l)];
		if (r.body < 0)
			return r.off;
		return body_pose(bodies[static_cast<size_t>(r.body)].b) * r.off;
	}

	dBodyID body_of(int bi) const { return bi < 0 ? nullptr : bodies[static_cast<size_t>(bi)].b; }

	/// The links with mass at chain positions [b, e), frames f at q = 0.
	template <class It> Part composite(const std::vector<Eigen::Isometry3d> &f, It b, It e) const
	{
		Part p;
		for (It i = b; i != e; ++i) {
			const Link &l = m.links[static_cast<size_t>(m.joints[static_cast<size_t>(kin.chain()[*i])].child)];
			const Eigen::Isometry3d tc = base * f[*i + 1] * pose_to_iso(l.com);
			p.mass += l.mass_kg;
			p.com += l.mass_kg * tc.translation();
		}
		p.com /= p.mass;
		for (It i = b; i != e; ++i) {
			const Link &l = m.links[static_cast<size_t>(m.joints[static_cast<size_t>(kin.chain()[*i])].child)];
			const Eigen::Isometry3d tc = base * f[*i + 1] * pose_to_iso(l.com);
			Eigen::Matrix3d in;
			in << l.ixx, l.ixy, l.ixz, l.ixy, l.iyy, l.iyz, l.ixz, l.iyz, l.izz;
			const Eigen::Vector3d d = tc.translation() - p.com;
			p.inertia += tc.linear() * in * tc.linear().transpose() +
				     l.mass_kg * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
		}
		return p;
	}

	void build()
	{
		if (!(cfg.physics_hz >= 100 && cfg.physics_hz <= 1e6))
			fail("physics_hz must be in 100..1e6");
		if (cfg.friction_scale < 0 || cfg.damping_scale < 0 || !std::isfinite(cfg.friction_scale) ||
		    !std::isfinite(cfg.damping_scale))
			fail("friction_scale and damping_scale must be finite and >= 0");
		// a Scene may come from code, not only from the parser: the same checks
		if (!(sc.max_contacts >= 1 && sc.max_contacts <= kSceneMaxContacts))
			fail("scene: max_contacts must be 1.." + std::to_string(kSceneMaxContacts));
		for (const SceneBox &b : sc.boxes) {
			bool ok = b.size[0] > 0 && b.size[1] > 0 && b.size[2] > 0 && (b.is_static || b.kinematic || b.mass_kg > 0) &&
				  b.contact.mu >= 0 && b.contact.stiffness_n_m > 0 && b.contact.damping_n_s_m >= 0 &&
				  std::isfinite(b.contact.mu + b.contact.stiffness_n_m + b.contact.damping_n_s_m);
			for (size_t i = 0; i < 3; i++)
				ok = ok && std::isfinite(b.size[i]) && std::isfinite(b.pose.xyz[i]) &&
				     std::isfinite(b.pose.rpy[i]);
			if (!ok || !std::isfinite(b.mass_kg))
				fail("scene: box '" + b.name + "' has a non-positive size or mass, or bad contact values");
		}
		for (size_t i = 0; i < 3; i++)
			if (!std::isfinite(sc.robot.xyz[i] + sc.robot.rpy[i]))
				fail("scene: the robot pose is not finite");
		if (!(cfg.stick_damping_nms > 0 && std::isfinite(cfg.stick_damping_nms)))
			fail("stick_damping_nms must be finite and > 0");
		if (!(cfg.distance.max_m > cfg.distance.min_m && cfg.distance.min_m >= 0))
			fail("distance sensor: need 0 <= min_m < max_m");
		const double gn = std::sqrt(sc.gravity[0] * sc.gravity[0] + sc.gravity[1] * sc.gravity[1] +
					    sc.gravity[2] * sc.gravity[2]);
		if (!(gn <= kMaxGravity))
			fail("gravity must be finite and at most 100 m/s^2");
		if (kin.dof() > kMaxJoints)
			fail("more than " + std::to_string(kMaxJoints) + " actuated joints");
		const std::vector<int> &chain = kin.chain();
		if (m.links.size() != chain.size() + 1) {
			for (size_t i = 0; i < m.links.size(); i++) {
				bool on = static_cast<int>(i) == m.root;
				for (int j : chain)
					on = on || m.joints[static_cast<size_t>(j)].child == static_cast<int>(i);
				if (!on)
					fail("link '" + m.links[i].name + "' is not on the chain from '" +
					     m.links[static_cast<size_t>(m.root)].name + "' to '" + cfg.tool_frame +
					     "' (the plant simulates serial chains only)");
			}
		}
		h = 1.0 / cfg.physics_hz;
		base = pose_to_iso(sc.robot);

		ode_init_once();
		world = dWorldCreate();
		dWorldSetGravity(world, sc.gravity[0], sc.gravity[1], sc.gravity[2]);
		dWorldSetERP(world, 0.2);
		dWorldSetCFM(world, 1e-9);
		dWorldSetQuickStepNumIterations(world, cfg.quickstep_iterations);
		dWorldSetContactSurfaceLayer(world, 0);
		space = dSimpleSpaceCreate(nullptr);
		contacts = dJointGroupCreate(0);
		size_t ntags = sc.boxes.size();
		for (const Link &l : m.links)
			ntags += l.collisions.size();
		tags.reserve(ntags); // geoms point into it: no reallocation after this

		// bodies and link frames at q = 0. Links with mass joined by fixed
		// joints become one ODE body (the composite mass at the composite
		// centre of mass): an ODE fixed joint costs 6 rows of the step's dense
		// solve (~ rows^3). The F/T joint is merged too when nothing moves
		// beyond it: its wrench then follows from the tool part's own motion
		// (Newton-Euler, see ft_from_motion); otherwise it stays an ODE fixed
		// joint with feedback.
		const std::vector<double> zero(static_cast<size_t>(kin.dof()), 0.0);
		std::vector<Eigen::Isometry3d> f;
		kin.link_frames(zero.data(), f);
		const int ftj = cfg.ft_joint.empty() ? -1 : m.joint_index(cfg.ft_joint);
		size_t ft_k = chain.size(); // chain position of the F/T joint
		bool ft_terminal = true;    // no moving joint beyond it
		for (size_t k = 0; k < chain.size(); k++) {
			if (chain[k] == ftj)
				ft_k = k;
			else if (k > ft_k && m.joints[static_cast<size_t>(chain[k])].type != JointType::fixed)
				ft_terminal = false;
		}
		std::vector<int> group(m.links.size(), -1);       // body of each link, -1: the world
		std::vector<std::vector<size_t>> members;          // chain positions of each body's links with mass
		for (size_t k = 0; k < chain.size(); k++) {
			const Joint &j = m.joints[static_cast<size_t>(chain[k])];
			const int pg = group[static_cast<size_t>(j.parent)];
			const bool merge = !m.links[static_cast<size_t>(j.child)].has_inertial ||
					   (j.type == JointType::fixed && cfg.merge_fixed_joints &&
					    (chain[k] != ftj || (ft_terminal && pg >= 0)));
			if (merge) {
				group[static_cast<size_t>(j.child)] = pg;
				if (pg >= 0 && m.links[static_cast<size_t>(j.child)].has_inertial)
					members[static_cast<size_t>(pg)].push_back(k);
				continue;
			}
			group[static_cast<size_t>(j.child)] = static_cast<int>(members.size());
			members.push_back({k});
		}
		for (const std::vector<size_t> &mem : members) {
			const Part pt = composite(f, mem.begin(), mem.end());
			BodyRec br;
			br.b = dBodyCreate(world);
			br.link = m.joints[static_cast<size_t>(chain[mem[0]])].child;
			br.mass = pt.mass;
			// body frame: the composite com, turned as the first link's principal frame
			Eigen::Isometry3d tb = base * f[mem[0] + 1] *
					       pose_to_iso(m.links[static_cast<size_t>(br.link)].com);
			tb.translation() = pt.com;
			br.inertia = tb.linear().transpose() * pt.inertia * tb.linear();
			br.inertia = 0.5 * (br.inertia + br.inertia.transpose()).eval();
			const Eigen::Matrix3d &in = br.inertia;
			dMass dm;
			dMassSetParameters(&dm, pt.mass, 0, 0, 0, in(0, 0), in(1, 1), in(2, 2), in(0, 1), in(0, 2),
					   in(1, 2));
			dBodySetMass(br.b, &dm);
			set_body_pose(br.b, tb);
			bodies.push_back(br);
		}
		links.assign(m.links.size(), LinkRec());
		links[static_cast<size_t>(m.root)].off = base;
		for (size_t k = 0; k < chain.size(); k++) {
			const int l = m.joints[static_cast<size_t>(chain[k])].child;
			LinkRec &lr = links[static_cast<size_t>(l)];
			const Eigen::Isometry3d tw = base * f[k + 1];
			lr.body = group[static_cast<size_t>(l)];
			lr.off = lr.body < 0 ? tw : body_pose(bodies[static_cast<size_t>(lr.body)].b).inverse() * tw;
		}
		n_arm_bodies = bodies.size();
		if (ftj >= 0 && ft_k < chain.size()) {
			const Joint &j = m.joints[static_cast<size_t>(ftj)];
			const int pg = group[static_cast<size_t>(j.parent)], cg_ = group[static_cast<size_t>(j.child)];
			if (j.type == JointType::fixed && pg >= 0 && pg == cg_) { // merged: the tool part
				std::vector<size_t> tool;
				for (size_t k = ft_k; k < chain.size(); k++)
					if (m.links[static_cast<size_t>(m.joints[static_cast<size_t>(chain[k])].child)].has_inertial)
						tool.push_back(k);
				tool_part.assign(m.links.size(), 0);
				for (size_t k = ft_k; k < chain.size(); k++)
					tool_part[static_cast<size_t>(m.joints[static_cast<size_t>(chain[k])].child)] = 1;
				const Part pt = composite(f, tool.begin(), tool.end());
				const Eigen::Isometry3d bi = body_pose(bodies[static_cast<size_t>(pg)].b).inverse();
				ft_motion = true;
				ft_body = pg;
				ft_link = j.child;
				ft_mass = pt.mass;
				ft_com_b = bi * pt.com;
				ft_inertia_b = bi.linear() * pt.inertia * bi.linear().transpose();
			}
		}

		// joints
		for (size_t k = 0; k < chain.size(); k++) {
			const int ji = chain[k];
			const Joint &j = m.joints[static_cast<size_t>(ji)];
			const LinkRec &pr = links[static_cast<size_t>(j.parent)];
			const LinkRec &cr = links[static_cast<size_t>(j.child)];
			if (!m.links[static_cast<size_t>(j.child)].has_inertial) {
				if (ji == m.joint_index(cfg.ft_joint))
					fail("F/T joint '" + cfg.ft_joint + "' needs links with mass on both sides");
				continue;
			}
			if (j.type == JointType::fixed && pr.body == cr.body)
				continue; // merged into one body
			const Eigen::Isometry3d tw = base * f[k + 1];
			dBodyID pb = body_of(pr.body), cb = body_of(cr.body);
			if (j.type == JointType::fixed) {
				dJointID fj = dJointCreateFixed(world, nullptr);
				dJointAttach(fj, pb, cb);
				dJointSetFixed(fj);
				if (ji == m.joint_index(cfg.ft_joint)) {
					if (!pb)
						fail("F/T joint '" + cfg.ft_joint + "' needs links with mass on both sides");
					ft_j = fj;
					ft_parent_body = pr.body;
					ft_link = j.child;
					dJointSetFeedback(fj, &ft_fb);
				}
				continue;
			}
			JointRec r;
			r.mj = ji;
			r.parent_body = pr.body;
			r.child_body = cr.body;
			const Eigen::Vector3d axis_link(j.axis[0], j.axis[1], j.axis[2]);
			const Eigen::Vector3d axis_w = tw.linear() * axis_link;
			r.axis_child = body_pose(cb).linear().transpose() * axis_w;
			r.j = dJointCreateHinge(world, nullptr);
			dJointAttach(r.j, pb, cb);
			dJointSetHingeAnchor(r.j, tw.translation().x(), tw.translation().y(), tw.translation().z());
			dJointSetHingeAxis(r.j, axis_w.x(), axis_w.y(), axis_w.z());
			// which way does ODE count? turn the child by +0.1 rad and look
			const Eigen::Isometry3d cpose = body_pose(cb);
			Eigen::Isometry3d turned = cpose;
			turned.linear() = Eigen::AngleAxisd(0.1, axis_w).toRotationMatrix() * cpose.linear();
			set_body_pose(cb, turned);
			r.sign = dJointGetHingeAngle(r.j) > 0 ? 1.0 : -1.0;
			set_body_pose(cb, cpose);
			dJointSetHingeAxis(r.j, axis_w.x(), axis_w.y(), axis_w.z());
			r.limited = j.type == JointType::revolute;
			r.lo = j.lower;
			r.hi = j.upper;
			r.effort = j.has_limit ? j.effort : 1e9;
			r.friction = j.friction * cfg.friction_scale;
			r.damping = j.damping * cfg.damping_scale;
			dJointSetHingeParam(r.j, dParamStopERP, cfg.stop_erp);
			dJointSetHingeParam(r.j, dParamStopCFM, cfg.stop_cfm);
			dJointSetHingeParam(r.j, dParamBounce, 0);
			dJointSetHingeParam(r.j, dParamVel, 0);
			dJointSetHingeParam(r.j, dParamFMax, r.friction);
			joints.push_back(r);
			set_stops(joints.back());
		}
		if (!cfg.ft_joint.empty() && !ft_j && !ft_motion) {
			const int fj = m.joint_index(cfg.ft_joint);
			if (fj < 0)
				fail("no joint named '" + cfg.ft_joint + "' for the F/T sensor");
			fail("F/T joint '" + cfg.ft_joint + "' must be a fixed joint on the chain to '" +
			     cfg.tool_frame + "'");
		}
		tool_link = m.link_index(cfg.tool_frame);
		// 1/(M^-1)_ii = min of 2 KE over motions with qd_i = 1 >= the
		// rotational energy of the joint's two bodies alone, whose angular
		// rates differ by the axis: >= 1 / (1/lmin(I_child) + 1/lmin(I_parent))
		// (the world as parent: the child's inertia about the axis). Then
		// lmax(h M^-1 B) <= h sum_i b_i (M^-1)_ii.
		for (const JointRec &r : joints) {
			const auto lmin = [this](int bi) {
				return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(bodies[static_cast<size_t>(bi)].inertia)
					.eigenvalues()
					.minCoeff();
			};
			const Eigen::Matrix3d &ic = bodies[static_cast<size_t>(r.child_body)].inertia;
			const double jc = r.parent_body < 0 ? r.axis_child.dot(ic * r.axis_child) : lmin(r.child_body);
			const double j = r.parent_body < 0 ? jc : 1.0 / (1.0 / jc + 1.0 / lmin(r.parent_body));
			damping_rate += r.damping / j;
		}

		// the arm's collision shapes
		for (size_t li = 0; li < m.links.size(); li++) {
			const Link &l = m.links[li];
			if (l.collisions.empty())
				continue;
			const LinkRec &lr = links[li];
			for (const Collision &c : l.collisions) {
				dGeomID g = nullptr;
				if (c.shape == Collision::Shape::sphere)
					g = dCreateSphere(space, c.size[0]);
				else if (c.shape == Collision::Shape::box)
					g = dCreateBox(space, c.size[0], c.size[1], c.size[2]);
				else
					g = dCreateCapsule(space, c.size[0], c.size[1]);
				tags.push_back(Tag{kArm, static_cast<int>(li)});
				dGeomSetData(g, &tags.back());
				const Eigen::Isometry3d off = lr.off * pose_to_iso(c.origin);
				if (lr.body < 0) {
					dMatrix3 r;
					to_ode(off.linear(), r);
					dGeomSetRotation(g, r);
					dGeomSetPosition(g, off.translation().x(), off.translation().y(), off.translation().z());
				} else {
					dGeomSetBody(g, bodies[static_cast<size_t>(lr.body)].b);
					dMatrix3 r;
					to_ode(off.linear(), r);
					dGeomSetOffsetRotation(g, r);
					dGeomSetOffsetPosition(g, off.translation().x(), off.translation().y(),
							       off.translation().z());
				}
				arm_geoms.push_back(g);
			}
		}

		// the scene
		for (size_t i = 0; i < sc.boxes.size(); i++) {
			const SceneBox &sb = sc.boxes[i];
			BoxRec br;
			br.c = sb.contact;
			br.g = dCreateBox(space, sb.size[0], sb.size[1], sb.size[2]);
			br.b = nullptr;
			tags.push_back(Tag{kBox, static_cast<int>(i)});
			dGeomSetData(br.g, &tags.back());
			const Eigen::Isometry3d t = pose_to_iso(sb.pose);
			if (sb.is_static) {
				dMatrix3 r;
				to_ode(t.linear(), r);
				dGeomSetRotation(br.g, r);
				dGeomSetPosition(br.g, t.translation().x(), t.translation().y(), t.translation().z());
			} else if (sb.kinematic) {
				// moved by set_kinematic_motion(); infinite mass for the
				// solver, so contacts push the arm, never the box
				br.b = dBodyCreate(world);
				dBodySetKinematic(br.b);
				dBodySetAutoDisableFlag(br.b, 0);
				set_body_pose(br.b, t);
				dGeomSetBody(br.g, br.b);
				br.kinematic = true;
			} else {
				BodyRec b;
				b.b = dBodyCreate(world);
				b.link = -1;
				b.mass = sb.mass_kg;
				dMass dm;
				dMassSetBoxTotal(&dm, sb.mass_kg, sb.size[0], sb.size[1], sb.size[2]);
				dBodySetMass(b.b, &dm);
				// a workpiece at rest sleeps (its island is not solved) until
				// something awake touches it
				dBodySetAutoDisableFlag(b.b, 1);
				b.inertia = from_ode(dm.I);
				set_body_pose(b.b, t);
				dGeomSetBody(br.g, b.b);
				br.b = b.b;
				br.body = static_cast<int>(bodies.size());
				bodies.push_back(b);
			}
			boxes.push_back(br);
		}
		ray = dCreateRay(nullptr, cfg.distance.max_m);
		snap.resize(bodies.size());
		update_joints();
	}

	void set_stops(JointRec &r)
	{
		double lo = -dInfinity, hi = dInfinity;
		if (r.limited) {
			const double l = r.lo - r.ref, u = r.hi - r.ref;
			lo = r.sign > 0 ? l : -u;
			hi = r.sign > 0 ? u : -l;
			if (lo < -M_PI + 0.1)
				lo = -dInfinity;
			if (hi > M_PI - 0.1)
				hi = dInfinity;
		}
		dJointSetHingeParam(r.j, dParamLoStop, -dInfinity);
		dJointSetHingeParam(r.j, dParamHiStop, hi);
		dJointSetHingeParam(r.j, dParamLoStop, lo);
		r.ode_lo = lo;
		r.ode_hi = hi;
	}

	/// Friction and damping for the coming step (see ArmConfig::Friction).
	/// At a stop ODE would add a powered motor's fmax as a torque into the
	/// stop, so no motor row there: the stop holds the joint.
	void set_friction(JointRec &r, const Eigen::Vector3d &axis_w, dBodyID cb)
	{
		const double a = r.sign * (r.q - r.ref);
		if (a <= r.ode_lo || a >= r.ode_hi) {
			dJointSetHingeParam(r.j, dParamFMax, 0);
			r.sliding = false;
			return;
		}
		if (cfg.friction == ArmConfig::Friction::lcp) {
			dJointSetHingeParam(r.j, dParamFMax, r.friction + r.damping * std::abs(r.qd));
			return;
		}
		double b = r.damping;
		if (r.friction > 0 && !r.sliding) {
			b += cfg.stick_damping_nms;
		} else {
			// sliding (or no friction): Coulomb and, where it is stable
			// (see damping_rate), the viscous damping explicitly, no row
			double t = r.friction > 0 ? -r.slide_dir * r.friction : 0.0;
			if (h * damping_rate < 1) {
				t -= b * r.qd;
				b = 0;
			}
			if (t != 0) {
				const Eigen::Vector3d tv = t * axis_w;
				dBodyAddTorque(cb, tv.x(), tv.y(), tv.z());
				if (r.parent_body >= 0)
					dBodyAddTorque(body_of(r.parent_body), -tv.x(), -tv.y(), -tv.z());
			}
		}
		if (b > 0) {
			dJointSetHingeParam(r.j, dParamCFM, 1.0 / b);
			dJointSetHingeParam(r.j, dParamFMax, dInfinity);
		} else {
			dJointSetHingeParam(r.j, dParamFMax, 0);
		}
	}

	/// stick <-> slide after a step (stick_damper model)
	void update_friction(JointRec &r) const
	{
		if (cfg.friction != ArmConfig::Friction::stick_damper || r.friction <= 0)
			return;
		const double v_stick = r.friction / cfg.stick_damping_nms;
		if (!r.sliding) {
			if (std::abs(r.qd) > v_stick) {
				r.sliding = true;
				r.slide_dir = r.qd > 0 ? 1.0 : -1.0;
			}
		} else if (r.qd * r.slide_dir < v_stick) {
			r.sliding = false;
		}
	}

	void rebase(JointRec &r)
	{
		dVector3 a;
		dJointGetHingeAxis(r.j, a);
		dJointSetHingeAxis(r.j, a[0], a[1], a[2]);
		r.ref = r.q;
		set_stops(r);
	}

	void update_joints()
	{
		for (JointRec &r : joints) {
			const double a = r.sign * dJointGetHingeAngle(r.j);
			r.q = r.ref + a;
			const dBodyID cb = body_of(r.child_body);
			const Eigen::Vector3d axis_w = from_ode(dBodyGetRotation(cb)) * r.axis_child;
			Eigen::Vector3d w = v3(dBodyGetAngularVel(cb));
			if (r.parent_body >= 0)
				w -= v3(dBodyGetAngularVel(body_of(r.parent_body)));
			r.qd = axis_w.dot(w);
		}
	}

	/// Finite, and no body faster than a real cell allows: a diverging state
	/// is caught before ODE's own asserts (which abort) see it.
	bool sane_state() const
	{
		for (const BodyRec &b : bodies) {
			const dReal *vs[4] = {dBodyGetPosition(b.b), dBodyGetQuaternion(b.b),
					      dBodyGetLinearVel(b.b), dBodyGetAngularVel(b.b)};
			for (int k = 0; k < 4; k++)
				for (int i = 0; i < (k == 1 ? 4 : 3); i++)
					if (!std::isfinite(vs[k][i]))
						return false;
			if (v3(vs[2]).squaredNorm() > kMaxLinVel * kMaxLinVel ||
			    v3(vs[3]).squaredNorm() > kMaxAngVel * kMaxAngVel ||
			    v3(vs[0]).squaredNorm() > kMaxDistance * kMaxDistance)
				return false;
		}
		return true;
	}

	static void near_cb(void *data, dGeomID a, dGeomID b)
	{
		static_cast<Impl *>(data)->near(a, b);
	}

	void near(dGeomID a, dGeomID b)
	{
		const Tag *ta = static_cast<const Tag *>(dGeomGetData(a));
		const Tag *tb = static_cast<const Tag *>(dGeomGetData(b));
		if (ta->kind == kArm && tb->kind == kArm)
			return;
		dBodyID ba = dGeomGetBody(a), bb = dGeomGetBody(b);
		const bool da = ba && !dBodyIsKinematic(ba), db = bb && !dBodyIsKinematic(bb);
		if (!da && !db)
			return; // static or kinematic on static or kinematic: nothing to solve
		if (!da) {
			std::swap(a, b);
			std::swap(ta, tb);
			std::swap(ba, bb);
		}
		const bool dyn_b = bb && !dBodyIsKinematic(bb);
		if (!dBodyIsEnabled(ba) && (!dyn_b || !dBodyIsEnabled(bb)))
			return; // asleep on something asleep, static or kinematic: nothing to solve
		const int room = std::min(kMaxStepContacts - ncontacts, sc.max_contacts);
		if (room <= 0)
			return;
		const int n = dCollide(a, b, room, cg, sizeof(dContactGeom));
		if (n <= 0)
			return;
		const ContactParams &ca = ta->kind == kBox ? boxes[static_cast<size_t>(ta->index)].c : sc.contact;
		const ContactParams &cb = tb->kind == kBox ? boxes[static_cast<size_t>(tb->index)].c : sc.contact;
		const double k = std::min(ca.stiffness_n_m, cb.stiffness_n_m);
		const double c = std::max(ca.damping_n_s_m, cb.damping_n_s_m);
		dContact ct{};
		ct.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
		ct.surface.mu = std::min(ca.mu, cb.mu);
		ct.surface.soft_erp = h * k / (h * k + c);
		ct.surface.soft_cfm = 1.0 / (h * k + c);
		// a kinematic body (bb) enters the contact rows with its velocity:
		// the belt carries what it touches; its infinite mass is never pushed
		for (int i = 0; i < n; i++) {
			ct.geom = cg[i];
			dJointID j = dJointCreateContact(world, contacts, &ct);
			dJointAttach(j, ba, bb);
			dJointSetFeedback(j, &cfb[ncontacts]);
			crec[ncontacts] = Contact{ta, tb};
			ncontacts++;
			if (ta->kind != tb->kind)
				boxes[static_cast<size_t>(ta->kind == kBox ? ta->index : tb->index)].touched = true;
		}
		cnt.contacts += static_cast<uint64_t>(n);
	}

	int step(double dt)
	{
		if (!(dt > 0 && dt <= 0.01))
			return PRIMO_ERANGE;
		h = dt; // the contact softness (ERP, CFM) depends on the step
		for (size_t i = 0; i < bodies.size(); i++) {
			const dReal *p = dBodyGetPosition(bodies[i].b), *q = dBodyGetQuaternion(bodies[i].b);
			std::copy(p, p + 3, snap[i].pos);
			std::copy(q, q + 4, snap[i].quat);
		}
		for (JointRec &r : joints) {
			const dBodyID cb = body_of(r.child_body);
			const Eigen::Vector3d axis_w = from_ode(dBodyGetRotation(cb)) * r.axis_child;
			const Eigen::Vector3d t = r.tau * axis_w;
			dBodyAddTorque(cb, t.x(), t.y(), t.z());
			if (r.parent_body >= 0)
				dBodyAddTorque(body_of(r.parent_body), -t.x(), -t.y(), -t.z());
			set_friction(r, axis_w, cb);
		}
		ncontacts = 0;
		for (BoxRec &b : boxes)
			b.touched = false;
		dSpaceCollide(space, this, &Impl::near_cb);
		if (ft_motion) {
			const dBodyID fb = body_of(ft_body);
			ft_v0 = v3(dBodyGetLinearVel(fb));
			ft_w0 = v3(dBodyGetAngularVel(fb));
			ft_p0 = v3(dBodyGetPosition(fb));
			ft_r0 = from_ode(dBodyGetRotation(fb));
		}
		if (cfg.quickstep)
			dWorldQuickStep(world, dt);
		else
			dWorldStep(world, dt);
		for (BoxRec &b : boxes)
			b.force.setZero();
		for (int i = 0; i < ncontacts; i++) {
			const Eigen::Vector3d f1 = v3(cfb[i].f1); // on a's body, the dynamic one
			if (crec[i].b->kind == kBox && crec[i].a->kind == kArm)
				boxes[static_cast<size_t>(crec[i].b->index)].force -= f1;
			if (crec[i].a->kind == kBox && crec[i].b->kind == kArm)
				boxes[static_cast<size_t>(crec[i].a->index)].force += f1;
		}
		if (ft_motion)
			ft_from_motion(dt);
		dJointGroupEmpty(contacts);
		cnt.steps++;
		if (!sane_state()) {
			for (size_t i = 0; i < bodies.size(); i++) {
				dBodySetPosition(bodies[i].b, snap[i].pos[0], snap[i].pos[1], snap[i].pos[2]);
				dBodySetQuaternion(bodies[i].b, snap[i].quat);
				dBodySetLinearVel(bodies[i].b, 0, 0, 0);
				dBodySetAngularVel(bodies[i].b, 0, 0, 0);
			}
			for (JointRec &r : joints) {
				r.tau = 0;
				r.sliding = false;
			}
			for (BoxRec &b : boxes)
				b.force.setZero();
			ft_valid = false;
			cnt.nonfinite_states++;
			update_joints();
			return PRIMO_ENONFINITE;
		}
		ft_valid = ft_j != nullptr || ft_motion;
		t_s += dt;
		update_joints();
		for (JointRec &r : joints) {
			update_friction(r);
			if (std::abs(r.q - r.ref) > 1.0)
				rebase(r);
		}
		return PRIMO_OK;
	}

	/// The wrench the tool part applies to the rest of its body over the
	/// last step (world frame, about the sensor origin at the step's start):
	/// the tool part moves with its body, so the flange's wrench on it is
	/// what its velocity change needs beyond gravity and its contacts
	/// (Newton-Euler, discretised as ODE does: velocities at the start-of-step
	/// geometry, explicit gyroscopic term) — what the fixed joint's rows
	/// would have carried.
	void ft_from_motion(double dt)
	{
		Eigen::Vector3d fc = Eigen::Vector3d::Zero(), tc = Eigen::Vector3d::Zero(); // about the body com
		for (int i = 0; i < ncontacts; i++) {
			if (crec[i].a->kind == kArm && tool_part[static_cast<size_t>(crec[i].a->index)]) {
				fc += v3(cfb[i].f1);
				tc += v3(cfb[i].t1);
			}
			if (crec[i].b->kind == kArm && tool_part[static_cast<size_t>(crec[i].b->index)]) {
				fc += v3(cfb[i].f2);
				tc += v3(cfb[i].t2);
			}
		}
		const dBodyID fb = body_of(ft_body);
		const Eigen::Vector3d g(sc.gravity[0], sc.gravity[1], sc.gravity[2]);
		const Eigen::Vector3d r = ft_r0 * ft_com_b, c = ft_p0 + r;
		const Eigen::Vector3d dw = v3(dBodyGetAngularVel(fb)) - ft_w0;
		const Eigen::Vector3d w1 = v3(dBodyGetAngularVel(fb));
		const Eigen::Vector3d a = (v3(dBodyGetLinearVel(fb)) - ft_v0 + dw.cross(r)) / dt + w1.cross(w1.cross(r));
		const Eigen::Matrix3d in = ft_r0 * ft_inertia_b * ft_r0.transpose();
		const Eigen::Vector3d f_on_tool = ft_mass * (a - g) - fc;
		const Eigen::Vector3d t_on_tool =
			in * (dw / dt) + ft_w0.cross(in * ft_w0) - (tc + (ft_p0 - c).cross(fc)); // about c
		ft_s = ft_p0 + ft_r0 * links[static_cast<size_t>(ft_link)].off.translation();
		ft_f = -f_on_tool;
		ft_t = -(t_on_tool + (c - ft_s).cross(f_on_tool));
	}

	void ft_true(double w[6]) const
	{
		if (!ft_valid) {
			std::fill(w, w + 6, 0.0);
			return;
		}
		const Eigen::Isometry3d s = link_world(ft_link);
		if (ft_motion) {
			const Eigen::Vector3d fs = s.linear().transpose() * ft_f, ts = s.linear().transpose() * ft_t;
			for (int i = 0; i < 3; i++) {
				w[i] = fs[i];
				w[3 + i] = ts[i];
			}
			return;
		}
		const Eigen::Vector3d f = v3(ft_fb.f1);
		const Eigen::Vector3d c1 = v3(dBodyGetPosition(body_of(ft_parent_body)));
		const Eigen::Vector3d t = v3(ft_fb.t1) + (c1 - s.translation()).cross(f);
		const Eigen::Vector3d fs = s.linear().transpose() * f, ts = s.linear().transpose() * t;
		for (int i = 0; i < 3; i++) {
			w[i] = fs[i];
			w[3 + i] = ts[i];
		}
	}

	double distance_true() const
	{
		const Eigen::Isometry3d t = link_world(tool_link);
		const Eigen::Vector3d p = t.translation(), d = t.linear().col(2);
		const double dmax = cfg.distance.max_m;
		double best = dmax;
		dGeomRaySetLength(ray, dmax);
		dGeomRaySet(ray, p.x(), p.y(), p.z(), d.x(), d.y(), d.z());
		for (const BoxRec &b : boxes) {
			if (dGeomBoxPointDepth(b.g, p.x(), p.y(), p.z()) >= 0)
				return cfg.distance.min_m; // the ray starts inside (pressed in)
			dContactGeom g;
			if (dCollide(ray, b.g, 1, &g, sizeof(g)) > 0 && g.depth < best)
				best = g.depth;
		}
		return std::clamp(best, cfg.distance.min_m, dmax);
	}

	double energy() const
	{
		const Eigen::Vector3d g(sc.gravity[0], sc.gravity[1], sc.gravity[2]);
		double e = 0;
		for (size_t i = 0; i < n_arm_bodies; i++) {
			const BodyRec &b = bodies[i];
			const Eigen::Vector3d v = v3(dBodyGetLinearVel(b.b)), w = v3(dBodyGetAngularVel(b.b));
			const Eigen::Matrix3d r = from_ode(dBodyGetRotation(b.b));
			const Eigen::Vector3d wl = r.transpose() * w;
			e += 0.5 * b.mass * v.squaredNorm() + 0.5 * wl.dot(b.inertia * wl);
			e -= b.mass * g.dot(v3(dBodyGetPosition(b.b)));
		}
		return e;
	}

	int set_state(const double *q, const double *qd)
	{
		const size_t n = joints.size();
		for (size_t i = 0; i < n; i++)
			if (!std::isfinite(q[i]) || (qd && !std::isfinite(qd[i])))
				return PRIMO_EINVAL;
		std::vector<Eigen::Isometry3d> f;
		kin.link_frames(q, f);
		const std::vector<int> &chain = kin.chain();
		Eigen::VectorXd qdv = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
		if (qd)
			for (size_t i = 0; i < n; i++)
				qdv[static_cast<Eigen::Index>(i)] = qd[i];
		int last = -1; // bodies follow the chain: each placed from its first link
		for (size_t k = 0; k < chain.size(); k++) {
			const LinkRec &lr = links[static_cast<size_t>(m.joints[static_cast<size_t>(chain[k])].child)];
			if (lr.body <= last)
				continue;
			last = lr.body;
			const BodyRec &b = bodies[static_cast<size_t>(lr.body)];
			const Eigen::Isometry3d tbase = f[k + 1] * lr.off.inverse(); // body in the base frame
			set_body_pose(b.b, base * tbase);
			const Eigen::Vector3d c = tbase.translation();
			const Eigen::VectorXd tw = kin.point_jacobian(q, k, c) * qdv;
			const Eigen::Vector3d v = base.linear() * tw.head<3>(), w = base.linear() * tw.tail<3>();
			dBodySetLinearVel(b.b, v.x(), v.y(), v.z());
			dBodySetAngularVel(b.b, w.x(), w.y(), w.z());
		}
		for (size_t i = 0; i < n; i++) {
			JointRec &r = joints[i];
			r.q = q[i];
			rebase(r);
			r.sliding = false;
		}
		update_joints();
		for (JointRec &r : joints)
			update_friction(r);
		ft_valid = false;
		return PRIMO_OK;
	}
};

Arm::Arm(const Model &m, const Scene &s, const ArmConfig &cfg) : p_(std::make_unique<Impl>(m, s, cfg))
{
	p_->build();
}

Arm::~Arm() = default;

int Arm::dof() const { return static_cast<int>(p_->joints.size()); }
double Arm::dt() const { return 1.0 / p_->cfg.physics_hz; }
double Arm::time_s() const { return p_->t_s; }
const Kinematics &Arm::kinematics() const { return p_->kin; }
const ArmConfig &Arm::config() const { return p_->cfg; }
const ArmCounters &Arm::counters() const { return p_->cnt; }

int Arm::apply_torques(const double *tau, int n)
{
	if (n != dof() || !tau)
		return PRIMO_EINVAL;
	for (int i = 0; i < n; i++) {
		if (!std::isfinite(tau[i])) {
			for (Impl::JointRec &r : p_->joints)
				r.tau = 0;
			p_->cnt.nonfinite_inputs++;
			return PRIMO_ENONFINITE;
		}
	}
	for (int i = 0; i < n; i++) {
		Impl::JointRec &r = p_->joints[static_cast<size_t>(i)];
		r.tau = std::clamp(tau[i], -r.effort, r.effort);
		if (r.tau != tau[i])
			p_->cnt.torque_clamps++;
	}
	return PRIMO_OK;
}

int Arm::step(double dt) { return p_->step(dt); }

void Arm::joint_state(double *q, double *qd) const
{
	for (size_t i = 0; i < p_->joints.size(); i++) {
		if (q)
			q[i] = p_->joints[i].q;
		if (qd)
			qd[i] = p_->joints[i].qd;
	}
}

int Arm::set_joint_state(const double *q, const double *qd)
{
	if (!q)
		return PRIMO_EINVAL;
	return p_->set_state(q, qd);
}

void Arm::ft_true(double w[6]) const { p_->ft_true(w); }

void Arm::ft_read(double w[6])
{
	p_->ft_true(w);
	const FtConfig &c = p_->cfg.ft;
	for (int i = 0; i < 6; i++) {
		const double sd = i < 3 ? c.noise_force_n : c.noise_torque_nm;
		w[i] += c.bias[static_cast<size_t>(i)] + (sd > 0 ? sd * p_->ft_rng.gauss() : 0.0);
	}
}

double Arm::distance_true() const { return p_->distance_true(); }

double Arm::distance_read()
{
	const DistanceConfig &c = p_->cfg.distance;
	double d = p_->distance_true();
	if (c.noise_m > 0)
		d = std::clamp(d + c.noise_m * p_->dist_rng.gauss(), c.min_m, c.max_m);
	return d;
}

Eigen::Vector3d Arm::contact_force_on(int box) const
{
	if (box < 0 || static_cast<size_t>(box) >= p_->boxes.size())
		return Eigen::Vector3d::Zero();
	return p_->boxes[static_cast<size_t>(box)].force;
}

bool Arm::touched(int box) const
{
	if (box < 0 || static_cast<size_t>(box) >= p_->boxes.size())
		return false;
	return p_->boxes[static_cast<size_t>(box)].touched;
}

int Arm::set_kinematic_motion(int box, const Eigen::Vector3d &pos, const Eigen::Vector3d &vel)
{
	if (box < 0 || static_cast<size_t>(box) >= p_->boxes.size() || !p_->boxes[static_cast<size_t>(box)].kinematic)
		return PRIMO_EINVAL;
	if (!pos.allFinite() || !vel.allFinite())
		return PRIMO_ENONFINITE;
	const dBodyID b = p_->boxes[static_cast<size_t>(box)].b;
	dBodySetPosition(b, pos.x(), pos.y(), pos.z());
	dBodySetLinearVel(b, vel.x(), vel.y(), vel.z());
	dBodySetAngularVel(b, 0, 0, 0);
	return PRIMO_OK;
}

Eigen::Isometry3d Arm::box_pose(int box) const
{
	const Impl::BoxRec &b = p_->boxes.at(static_cast<size_t>(box));
	Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
	t.linear() = from_ode(dGeomGetRotation(b.g));
	t.translation() = v3(dGeomGetPosition(b.g));
	return t;
}

Eigen::Isometry3d Arm::link_pose(int link) const
{
	if (link < 0 || static_cast<size_t>(link) >= p_->links.size())
		throw std::out_of_range("Arm::link_pose: no link " + std::to_string(link));
	return p_->link_world(link);
}
Eigen::Isometry3d Arm::base_pose() const { return p_->base; }
double Arm::energy_j() const { return p_->energy(); }

} // namespace primo::arm
