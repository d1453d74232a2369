// SPDX-License-Identifier: MIT
// Display functor of the PolyEllipsoid Shape (its own library, polyell_yade_gl.so, so that the
// physics library needs no Qt). The renderer has already moved the GL matrix to the body frame
// (State.pos, State.ori: the principal frame at the centroid); the octants are drawn in the shape
// frame after the fixed body -> shape transform. Octant (sx, sy, sz) is the image of the unit
// sphere's octant u under p = (a_x(sx) u_x, a_y(sy) u_y, a_z(sz) u_z), with outward normal
// ~ (u_x / a_x, u_y / a_y, u_z / a_z): the true surface, not a hull.
#include <lib/opengl/OpenGLWrapper.hpp>
#include <pkg/common/GLDrawFunctors.hpp>

#include "PolyEllipsoid.hpp"

namespace yade {

class Gl1_PolyEllipsoid : public GlShapeFunctor {
public:
	void go(const shared_ptr<Shape>&, const shared_ptr<State>&, bool, const GLViewInfo&) override;
	virtual ~Gl1_PolyEllipsoid();
	RENDERS(PolyEllipsoid);
	// clang-format off
	YADE_CLASS_BASE_DOC_STATICATTRS(Gl1_PolyEllipsoid,GlShapeFunctor,"Renders a :yref:`PolyEllipsoid`: its eight ellipsoid octants, each a grid on the image of a unit-sphere octant.",
		((int,quality,8,,"Divisions of each octant's quarter arcs (>= 1); the particle has 8 × 2 × quality² triangles."))
		((bool,wire,false,,"Only draw the grid lines."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(Gl1_PolyEllipsoid);

int  Gl1_PolyEllipsoid::quality = 8;
bool Gl1_PolyEllipsoid::wire    = false;

Gl1_PolyEllipsoid::~Gl1_PolyEllipsoid() { }

namespace {

	// Point of the unit sphere's first octant at grid node (i, j) of a q x q grid: polar angle
	// i/q * pi/2 from +z, azimuth j/q * pi/2 from +x.
	Vector3r unitOctant(int i, int j, int q)
	{
		const Real theta = 0.5 * M_PI * i / q, phi = 0.5 * M_PI * j / q;
		return Vector3r(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
	}

} // namespace

void Gl1_PolyEllipsoid::go(const shared_ptr<Shape>& cm, const shared_ptr<State>&, bool wire2, const GLViewInfo&)
{
	const auto& pe = static_cast<const PolyEllipsoid&>(*cm);
	const int   q  = std::max(1, quality);
	glColor3v(cm->color);
	glEnable(GL_NORMALIZE);
	glPushMatrix();
	// body frame -> shape frame: x_body = P^T (x_shape - c), P = principalOri (principal -> shape)
	const Matrix3r pt = pe.principalOri.conjugate().toRotationMatrix();
	const Vector3r t  = -(pt * pe.centroid);
	const double   m[16] = { pt(0, 0), pt(1, 0), pt(2, 0), 0, pt(0, 1), pt(1, 1), pt(2, 1), 0,
                                 pt(0, 2), pt(1, 2), pt(2, 2), 0, t[0],     t[1],     t[2],     1 }; // column-major
	glMultMatrixd(m);
	const bool lines = wire || wire2;
	if (lines) glDisable(GL_LIGHTING);
	for (int octant = 0; octant < 8; ++octant) {
		const Vector3r s((octant & 1) ? -1 : 1, (octant & 2) ? -1 : 1, (octant & 4) ? -1 : 1);
		const Vector3r a(pe.semiAxes[s[0] > 0 ? 0 : 1], pe.semiAxes[s[1] > 0 ? 2 : 3], pe.semiAxes[s[2] > 0 ? 4 : 5]);
		auto           vertex = [&](int i, int j) {
                        const Vector3r u = unitOctant(i, j, q).cwiseProduct(s);
                        glNormal3v(Vector3r(u.cwiseQuotient(a)));
                        glVertex3v(Vector3r(u.cwiseProduct(a)));
		};
		// Reflections by an odd number of axes reverse the winding; keep faces outward.
		const bool flip = (s[0] * s[1] * s[2]) < 0;
		for (int i = 0; i < q; ++i) {
			if (lines) {
				glBegin(GL_LINE_STRIP);
				for (int j = 0; j <= q; ++j)
					vertex(i + 1, j);
				glEnd();
				glBegin(GL_LINE_STRIP);
				for (int k = 0; k <= q; ++k)
					vertex(k, i);
				glEnd();
				continue;
			}
			glBegin(GL_TRIANGLE_STRIP);
			for (int j = 0; j <= q; ++j) {
				vertex(flip ? i + 1 : i, j);
				vertex(flip ? i : i + 1, j);
			}
			glEnd();
		}
	}
	if (lines) glEnable(GL_LIGHTING);
	glPopMatrix();
}

} // namespace yade

namespace yade {
YADE_PLUGIN((Gl1_PolyEllipsoid));
} // namespace yade
