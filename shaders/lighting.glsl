// Fixed-function OpenGL lighting with the course's conventions: lights have white diffuse
// and specular and no ambient term, a global ambient multiplies the material's ambient,
// no attenuation, infinite viewer (half vector with (0, 0, 1)), spot exponent 0.

vec3 shade(vec3 P, vec3 N, Material m) {
    vec3 colour = m.emissive.rgb + frame.global_ambient.rgb * m.ambient.rgb;
    for (uint i = 0u; i < frame.light_count; ++i) {
        Light l = lights[i];
        vec3 L;
        if (l.position.w == 0.0) {
            L = normalize(l.position.xyz);
        } else {
            L = normalize(l.position.xyz - P);
            if (l.direction.w > -1.5 && dot(-L, normalize(l.direction.xyz)) < l.direction.w) {
                continue;   // outside the spot's cone: a hard edge, as with exponent 0
            }
        }
        float nl = dot(N, L);
        if (nl <= 0.0) {
            continue;
        }
        colour += nl * m.diffuse.rgb;
        float nh = max(dot(N, normalize(L + vec3(0.0, 0.0, 1.0))), 0.0);
        colour += (m.shininess > 0.0 ? pow(nh, m.shininess) : 1.0) * m.specular.rgb;
    }
    return colour;
}
